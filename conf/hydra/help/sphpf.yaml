# python -m sphpf.run --help. Hydra's default help lists every entry of every group, the
# schemas that sphpf registers for type checking (base_kernel, base_disk, ...) among them;
# this one lists the options a user picks, the files of conf/<group>/ (sphpf.run's
# resolver sphpf_config_groups reads them), then the composed config as Hydra's does.
app_name: sphpf
header: |
  python -m sphpf.run [group=option ...] [key=value ...]: one run of sphpf (-m: a sweep).
  Every key with its type, default and allowed values: the documentation's configuration
  reference (docs/_build/html/_generated/configuration.html).
footer: |
  Powered by Hydra (https://hydra.cc)
  Use --hydra-help to view Hydra specific help
template: |
  ${hydra.help.header}
  == Configuration groups ==
  Compose your configuration from those groups (group=option)

  ${sphpf_config_groups:}

  == Config ==
  Override anything in the config (foo.bar=value)

  $CONFIG

  ${hydra.help.footer}

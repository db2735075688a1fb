# @package _global_
# The narrow band (paper section 3): reproduces Fig. 24 (band particles coloured by psi at
# several times, a six-fold dendrite: model.mode = 6) and measures the band's accuracy on the
# section 4.3 case (model.mode = 4) in the disk: band spacing 0.02 on domain particles at 0.04
# and 0.06, RBF-GE and MLS-S4 domain particles (narrow_band=dendrite: U on the band, the
# isotropic MLS-S4 band stencil), theta0 = 0 and 45 degrees, the default job's sharp seed and
# the orientation studies' tanh seed, to t = 0.2 (32 runs, 5-10 s each on 2 cores). The
# report compares each run with full-domain runs at the band's spacing (narrow_band=off: the
# default job, and the same kernel's) given with --full, and with the converged FD tip 2.1062
# (benchmarks/results/fd_study.md).
#   python -m sphpf.run +experiment=narrow_band
#   python reports/narrow_band.py multirun/narrow_band/<date> [multirun/narrow_band_gauss/<date> ...] [--full DIR ...]
# (the Gauss band's runs: experiments/narrow_band_gauss.yaml); the full runs, e.g.
#   python -m sphpf.run -m narrow_band=off particles.spacing=0.02 kernel=rbf_ge,mls_s4 model.theta0=0,45 scene.width=0,0.0282843 t_end=0.2 output.every=100
defaults:
  - override /scene: seed
  - override /geometry: disk
  - override /particles: mesh
  - override /narrow_band: dendrite

narrow_band:
  spacing: 0.02
t_end: 0.2
output:
  every: 100
  snapshots: 6   # Fig. 24's panels: the band at six times

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/narrow_band/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      model.mode: 6,4
      particles.spacing: 0.04,0.06
      kernel: rbf_ge,mls_s4
      model.theta0: 0,45
      scene.width: 0,0.0282843  # the default job's sharp seed, and the orientation studies' tanh

# sphpf run configuration. The default job (no arguments): one seed in the disk of radius 3
# (paper Figs. 21-22), the paper's parameters, to t = 0.2; psi on the narrow band at the
# paper's spacing 0.02 (scene=seed's narrow_band=dendrite: MLS-S4's isotropic band stencil),
# T on mesh particles at 0.04 everywhere, RBF-GE with gamma = 0.01. Compose with overrides, e.g.
#   python -m sphpf.run narrow_band=off kernel=mls_s4 model.theta0=45  # psi on every particle
#   python -m sphpf.run scene=peaks particles=lattice kernel=rbf_ge gamma=0.01
#   python -m sphpf.run scene=diffusion_1d kernel=mls_s4
#   python -m sphpf.run -m kernel=rbf_ge,rbf_imq gamma=0.001,0.01,0.1
defaults:
  - base_config
  - particles: mesh
  - kernel: rbf_ge
  - output: default
  - geometry: disk
  - model: kobayashi
  - solver: sph_pfm
  - narrow_band: "off"
  - scene: seed  # after the groups a scene may override (pfhub_bm3, kr_steady_tip)
  - override hydra/help: sphpf  # lists the options a user picks, not the schemas
  - _self_

gamma: 0.01   # RBF shape parameter gamma (Eqs. 40-41), read by the rbf_* kernels
seed: 0       # master random seed (particles.seed follows it)
dt: null      # time step: a number, auto (0.9 x the operator's explicit bound), adaptive (solver.tolerance; ssprk2 or ssprk3) or null (scene default)
steps: null   # number of time steps (null: until t_end)
t_end: null   # end time (null: the scene's default)
cache:        # the discretization cache (particles, ghosts, interpolants, spectrum)
  enabled: true         # false: build afresh, store nothing
  dir: outputs/.cache   # entries keyed by the geometry, particles, kernel and boundary keys

hydra:
  run:
    dir: outputs/${scene.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: multirun/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra.job.num}
  job:
    chdir: false

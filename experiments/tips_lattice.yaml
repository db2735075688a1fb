# @package _global_
# Paper section 4.3 on particles: one seed at the centre of [0, 6]^2, lattice particles at
# the paper's spacing 0.02, every kernel family, to t = 0.2; compare each tip distance with
# the project's converged FD reference (benchmarks/results/fd_study.md).
#   python -m sphpf.run +experiment=tips_lattice
#   python reports/tips.py multirun/tips_lattice/<date>
defaults:
  - override /scene: seed
  - override /geometry: square
  - override /particles: lattice

geometry:
  length: 6.0
particles:
  spacing: 0.02
# the seed as the FD reference's: the Allen-Cahn tanh profile of width 2 sqrt(2) eps_bar, which
# samples the same disc at any resolution (a sharp seed is a first-order initial error)
scene:
  width: 0.0282843
t_end: 0.2
output:
  every: 250

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/tips_lattice/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: rbf_ge,mls_s4,mls_s3,rbf_imq,sph_gauss,sph_cubic,sph_wendland

# @package _global_
# Arm counts of a single dendrite for every kernel family at anisotropy modes 4 and 6
# (paper sections 4.2 and 4.4): lattice particles at the paper's spacing 0.02 on [0, 3.6]^2,
# until t = 0.12 (before the arms reach the walls). Each result.nc carries attrs arm_count.
#   python -m sphpf.run +experiment=arms hydra/launcher=joblib
defaults:
  - override /scene: seed
  - override /geometry: square
  - override /particles: lattice

geometry:
  length: 3.6
particles:
  spacing: 0.02
t_end: 0.12
output:
  every: 500

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/arms/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: sph_gauss,sph_cubic,sph_wendland,rbf_ge,rbf_imq,mls_s3,mls_s4
      model.mode: 4,6

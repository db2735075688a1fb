# @package _global_
# The finite-difference baseline on the paper's section 4.3 case at theta0 = 0 and 45 degrees:
# 300 x 300 cells on [0, 6]^2 (spacing 0.02), 5-point and isotropic 9-point Laplacians, the
# tanh seed of the converged reference, to t = 0.2 (dt = auto). The grid anisotropy of the
# paper's Fig. 20, to set beside experiments/disk_orientation.yaml.
#   python -m sphpf.run +experiment=fd_orientation
#   python reports/tips.py multirun/fd_orientation/<date> multirun/disk_orientation/<date>
defaults:
  - override /scene: seed
  - override /geometry: square
  - override /particles: lattice
  - override /solver: fd

geometry:
  length: 6.0
particles:
  spacing: 0.02
scene:
  width: 0.0282843
t_end: 0.2
output:
  every: 250

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/fd_orientation/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      solver.laplacian: 5,9
      model.theta0: 0,45

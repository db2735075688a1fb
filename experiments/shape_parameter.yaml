# @package _global_
# Paper section 4.2, Fig. 13: the RBF shape parameter and the dendrite it grows: RBF-GE and
# RBF-IMQ at gamma 0.001, 0.01 and 0.1, a 6-armed dendrite (mode 6, gamma0 9, the paper's
# section 4.2 parameters) from one seed at the centre of [0, 6]^2, lattice particles at the
# paper's spacing 0.02, dt = auto, to t = 0.2 (the paper: 6000 steps of 5e-5, t = 0.3; 0.2 keeps
# the arms clear of the walls and is the time of the converged reference).
# The paper found: the 0.5-isocontours of all shape parameters agree closely, the growth rate
# does not notably depend on gamma (Fig. 13).
#   python -m sphpf.run +experiment=shape_parameter
#   python reports/shape_parameter.py multirun/shape_parameter/<date>
defaults:
  - override /scene: seed
  - override /geometry: square
  - override /particles: lattice
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

geometry:
  length: 6.0
particles:
  spacing: 0.02
model:
  mode: 6
  gamma0: 9.0
# the tanh seed of the converged FD reference (width 2 sqrt(2) eps_bar)
scene:
  width: 0.0282843
t_end: 0.2
output:
  every: 250

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/shape_parameter/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: rbf_ge,rbf_imq
      gamma: 0.001,0.01,0.1

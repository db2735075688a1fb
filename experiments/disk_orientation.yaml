# @package _global_
# Paper Figs. 21-22, the main claim: on the disk with mesh particles the dendrite grows the
# same at theta0 = 0 and 45 degrees (a grid favours its axes; the 5-point FD tips differ by
# ~3 %). Spacing 0.02, to t = 0.2.
#   python -m sphpf.run +experiment=disk_orientation
#   python reports/tips.py multirun/disk_orientation/<date>
defaults:
  - override /scene: seed
  - override /geometry: disk
  - override /particles: mesh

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
    dir: multirun/disk_orientation/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: rbf_ge,mls_s4
      model.theta0: 0,45

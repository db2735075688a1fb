# @package _global_
# Karma and Rappel's 3D steady tip (PRL 77, 4050, 1996, Table I: Delta = 0.45, phase field
# P = 0.312, sigma* = 0.063; numerical solvability P = 0.324, sigma* = 0.0578) on the 3D
# narrow band (issue 30, item 6; docs: scenes/kr_steady_tip, "The 3D steady tip"): the
# Karma-Rappel model (model=karma_rappel_1998: D = 2, lambda = 3.19, d0 = 0.277 W0) with the
# raw eps4 = 0.0171 (the band's moment-corrected stencil reads an input 0.0171 as 0.017093 on
# the 3D anisotropy test, so calibrating would change it by 0.04 %), a 10 W0 sphere seed at
# the corner of an octant 384 W0 long in x and 160 W0 across (the x arm's tip ends about 7
# diffusion lengths D/V from the far wall and the side walls; Karma and Rappel's lattice is
# 200 x 200 x 400), phi and U on the band at 0.8 W0 (isotropic_lap4 stencil), U on heat
# particles at 3.2 W0 everywhere, read on the band's ring by tricubic rows, to t = 2400 tau0
# (the 288 W0 cube's run to t = 1200 had not settled; this one is about 1.5 h on 2 cores):
#   python -m sphpf.run +experiment=kr_steady_tip_3d
#   python reports/kr_steady_tip_3d.py multirun/kr_steady_tip_3d/<date>
defaults:
  - override /scene: kr_steady_tip
  - override /geometry: octant
  - override /narrow_band: fine_heat

model:
  undercooling: -0.45
  eps4: 0.0171
geometry:
  length: 384.0
  width: 160.0
particles:
  spacing: 3.2
narrow_band:
  spacing: 0.8
  stencil: isotropic_lap4
  fine_heat_ring: tricubic
scene:
  radius: 10.0
  record_interval: 5.0
  velocity_window: 100.0
t_end: 2400.0

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/kr_steady_tip_3d/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      narrow_band.spacing: "0.8"

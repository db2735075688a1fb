# @package _global_
# Paper section 4.3, Figs. 19-22: grid-induced anisotropy. One seed at the centre of [0, 6]^2 at
# theta0 = 0 and 45 degrees, by FD with the 5-point and the isotropic 9-point Laplacian on the
# 300 x 300 grid (spacing 0.02, Figs. 19-20), and by particles (RBF-GE gamma 0.01, MLS-S4) on
# unstructured mesh particles of the same square at spacing 0.02 (Figs. 21-22; the paper's
# particle domain is the disk of radius 3: the FD grid needs the square, and at t = 0.2 the arms
# are far from its walls). The tanh seed of the converged reference, dt = auto, to t = 0.2.
# The paper found: rotating the preferred direction moves FD's tips (Fig. 20), while the
# particles' 0.5-isocontours at 0 and 45 degrees agree, especially at the tips (Fig. 22).
#   python -m sphpf.run +experiment=grid_anisotropy
#   python reports/grid_anisotropy.py multirun/grid_anisotropy/<date>
defaults:
  - override /scene: seed
  - override /geometry: square
  - override /particles: mesh
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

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
    dir: multirun/grid_anisotropy/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      +method: fd5,fd9,rbf_ge,mls_s4
      model.theta0: 0,45

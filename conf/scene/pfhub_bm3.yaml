# PFHub benchmark 3 (usnistgov/pfhub benchmarks/benchmark3.ipynb): a quarter seed of radius 8
# (phi = 0 on the circle, tanh profile of width W0) at the corner (0, 0) of [0, 960]^2, U = -0.3
# everywhere, no flux on all sides, Karma-Rappel model (model=karma_rappel), to t = 1500.
# Defaults: particles.spacing null = 0.4 W0 (also solver=fd's grid, e.g. +method=fd9), t_end
# null = 1500. A reduced case: scene=pfhub_bm3 geometry.length=48 t_end=100.
# Records per output: time, solid_area, solid_fraction, free_energy, tip_phi0, tip_phi05; the
# final phi = 0 contour. PFHub upload files: python -m sphpf.export RUN_DIR --pfhub
# On the narrow band, converged (README: tip within 0.2 % of finer bands, heat particles and
# time steps), about 5 minutes on 2 cores: kernel=mls_s4 narrow_band=fine_heat_isotropic
# narrow_band.spacing=0.8 particles.spacing=2.4 (phi and U on band lattice nodes with the
# isotropic stencil, U on heat particles everywhere). The study: +experiment=pfhub_bm3.
defaults:
  - base_pfhub_bm3
  - override /model@_global_.model: karma_rappel
  - override /geometry@_global_.geometry: pfhub_bm3
  - override /particles@_global_.particles: lattice
  - _self_
name: pfhub_bm3
radius: 8.0       # seed radius R (phi = 0 on it), centred on the corner (0, 0)
dt_safety: 0.9    # dt=auto takes this fraction of the explicit bound

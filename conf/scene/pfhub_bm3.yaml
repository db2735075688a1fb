# PFHub benchmark 3 (usnistgov/pfhub benchmarks/benchmark3.ipynb): a quarter seed of radius 8
# (phi = 0 on the circle, tanh profile of width W0) at the corner (0, 0) of [0, 960]^2, U = -0.3
# everywhere, no flux on all sides, Karma-Rappel model (model=karma_rappel), to t = 1500.
# The bare default (python -m sphpf.run scene=pfhub_bm3) is the converged narrow-band run
# (docs: tip within 0.2 % of finer bands, heat particles and time steps; about 5 minutes on 2
# cores): MLS-S4, phi and U on band lattice nodes at 0.8 W0 with the isotropic stencil
# (narrow_band=pfhub_bm3), U on lattice heat particles at 2.4 W0 everywhere
# (particles=pfhub_bm3). The whole square at the particles' null default of 0.4 W0 (7.2
# million particles) is over the memory guard of a small machine; on particles or FD at 0.8:
#   python -m sphpf.run scene=pfhub_bm3 narrow_band=off particles.spacing=0.8 [+method=fd9]
# A reduced case: scene=pfhub_bm3 geometry.length=48 t_end=100.
# Records per output: time, solid_area, solid_fraction, free_energy, tip_phi0, tip_phi05; the
# final phi = 0 contour. PFHub upload files: python -m sphpf.export RUN_DIR --pfhub
# The study: +experiment=pfhub_bm3.
defaults:
  - base_pfhub_bm3
  - override /model@_global_.model: karma_rappel
  - override /geometry@_global_.geometry: pfhub_bm3
  - override /particles@_global_.particles: pfhub_bm3
  - override /kernel@_global_.kernel: mls_s4
  - override /narrow_band@_global_.narrow_band: pfhub_bm3
  - _self_
name: pfhub_bm3
radius: 8.0       # seed radius R (phi = 0 on it), centred on the corner (0, 0)
dt_safety: 0.9    # dt=auto takes this fraction of the explicit bound

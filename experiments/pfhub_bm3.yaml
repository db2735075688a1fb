# @package _global_
# PFHub benchmark 3a (usnistgov/pfhub benchmarks/benchmark3.ipynb: dendritic growth in the
# Karma-Rappel model, a quarter seed at the corner of [0, 960]^2, Delta = -0.3, D = 10, to
# t = 1500) on the narrow band, MLS-S4: phi and U on band lattice nodes at 1.0, 0.8 and 0.6
# W0 with the isotropic stencil (narrow_band=fine_heat_isotropic), U on lattice heat
# particles at 2.4 W0 everywhere else (3 runs on 2 cores; times in the docs' table under
# scene pfhub_bm3). The heat particles' spacing and the time step as more sweep directories
# (the report pairs the runs that differ in one of them):
#   python -m sphpf.run +experiment=pfhub_bm3 narrow_band.spacing=0.8 particles.spacing=4,1.6,1.2
#   python -m sphpf.run +experiment=pfhub_bm3 narrow_band.spacing=0.8 particles.spacing=4 scene.dt_safety=0.9,0.45
# The report tabulates each run at t = 1000 and 1500, the change of tip and solid area
# between runs that differ in one resolution key (band, heat particles, time step), tip
# against wall time, and overlays tip (phi = 0.5 along y = 0), solid area and free energy
# against time on the published PFHub 3a submissions stored in reports/data/pfhub_bm3/
# (sources in its README.md).
#   python -m sphpf.run +experiment=pfhub_bm3
#   python reports/pfhub_bm3.py multirun/pfhub_bm3/<date> [more sweep dirs]
defaults:
  - override /scene: pfhub_bm3
  - override /kernel: mls_s4
  - override /narrow_band: fine_heat_isotropic

particles:
  spacing: 2.4   # heat particles (W0): within 0.2 % (tip) of 1.6 and 1.2 (docs: scene pfhub_bm3)

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/pfhub_bm3/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      narrow_band.spacing: 1.0,0.8,0.6

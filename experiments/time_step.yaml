# @package _global_
# Time-step convergence of the full-domain run (narrow_band=off: one seed in the disk, mesh
# particles at 0.02, RBF-GE gamma 0.01, to t = 0.2): dt = scene.dt_safety x the explicit bound, halved twice.
# Forward Euler is first order in dt; the report takes the observed order from the three
# runs, extrapolates tip and solid fraction to dt -> 0 (Richardson) and gives each run's
# error against that beside its wall time: what the default dt (0.9 of the bound) costs in
# accuracy. The runs differ in dt only, so they share one discretization (the cache).
# Sub-cycled heat at psi's own bound (docs: Speed) in the same report:
#   python -m sphpf.run +experiment=time_step
#   python -m sphpf.run +experiment=time_step solver.heat_substeps=3 scene.dt_safety=0.9
#   python reports/time_step.py multirun/time_step/<date> [more sweep dirs]
defaults:
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

t_end: 0.2
output:
  plot: false

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/time_step/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      scene.dt_safety: 0.9,0.45,0.225

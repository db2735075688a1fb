# @package _global_
# Time-step convergence of the full-domain run (narrow_band=off: one seed in the disk, mesh
# particles at 0.02, RBF-GE gamma 0.01, to t = 0.2) for each integrator (solver.integrator):
# dt = 0.2 / N for N = 5564, 11128, 22256 (0.9, 0.45 and 0.225 of the explicit bound, which
# dt=auto's 0.9 reaches in 5564 steps): the last step lands on t = 0.2, so tip(0.2) is a
# record, not an interpolation between records (whose error would hide a time error of
# 1e-7). The report takes each integrator's observed order from its three runs (Euler: 1,
# ssprk2: 2, ssprk3: 3), extrapolates tip and solid fraction to dt -> 0 (Richardson) and
# gives each run's error against the most accurate limit beside its wall time: what a step
# of each integrator costs and buys. The runs differ in time stepping only, so they share
# one discretization (the cache).
# Sub-cycled heat at psi's own bound (docs: Speed) and error-controlled steps in the same
# report:
#   python -m sphpf.run +experiment=time_step
#   python -m sphpf.run +experiment=time_step solver.heat_substeps=3 dt=auto solver.integrator=euler
#   python -m sphpf.run +experiment=time_step dt=adaptive solver.integrator=ssprk2 solver.tolerance=1e-3,1e-4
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
      solver.integrator: euler,ssprk2,ssprk3
      dt: 3.594536304816679e-05,1.7972681524083394e-05,8.986340762041697e-06

# @package _global_
# The best integrator of each method (issue 32): study speed_vs_error (one seed at the centre
# of [0, 6]^2 on lattice particles, the tanh seed, dt = auto, to t = 0.2, tip(0.2) against the
# converged 2.1062, each run paying its own build) for three methods, MLS-S4, RBF-GE (gamma
# 0.01) and FD 9-point, each with forward Euler and SSP-RK2 (solver.integrator) at spacings
# 0.04, 0.03 and 0.025. SSP-RK2 costs two right-hand sides a step at Euler's step (its SSP
# coefficient is 1) and removes Euler's time error (-0.72 % of the tip on the full-domain
# run at 0.02, study time_step); the report names, per method, the integrator that reaches
# the method's finest Euler error cheapest. Every other method of speed_vs_error, or finer
# spacings, on the command line:
#   python -m sphpf.run +experiment=speed_vs_error_integrators
#   python -m sphpf.run +experiment=speed_vs_error_integrators +method=sph_wendland,mls_s3
#   python reports/speed_vs_error_integrators.py multirun/speed_vs_error_integrators/<date>
defaults:
  - speed_vs_error
  - _self_

hydra:
  sweep:
    dir: multirun/speed_vs_error_integrators/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      +method: mls_s4,rbf_ge,fd9
      solver.integrator: euler,ssprk2
      particles.spacing: 0.04,0.03,0.025

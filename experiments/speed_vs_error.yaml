# @package _global_
# Speed against error of every method on the dendrite: each kernel family (gamma 0.01 for the
# RBFs) on lattice particles and FD with the 5- and 9-point Laplacians, at spacings 0.04, 0.03,
# 0.025 and 0.02 (so each method is a curve), one seed at the centre of [0, 6]^2, the tanh seed,
# dt = auto, to t = 0.2. The error is that of tip(0.2) against the converged reference 2.1062
# (9-point FD refined to 600 per side and extrapolated, benchmarks/results/fd_study.md); the
# cost is the run's CPU seconds where every run recorded them (one thread: its wall time on an
# idle machine), else the wall time, split into build, spectrum and time loop. Not in the
# paper, which times only the interpolant build (Fig. 9, in study approximation). FD is cheap
# enough to add finer grids to the same report (0.0075 and 0.005: FD 9-point took 356 and
# 1,645 CPU s, FD 5-point 2,453 s at 0.005, one thread; the report extrapolates FD with its
# observed order where no run reaches an error, and says so); the narrow bands:
# experiments/speed_vs_error_bands.yaml, their sweep directories given to the same report:
#   python -m sphpf.run +experiment=speed_vs_error +method=fd5,fd9 particles.spacing=0.015,0.01,0.0075,0.005
#   python -m sphpf.run +experiment=speed_vs_error
#   python reports/speed_vs_error.py multirun/speed_vs_error/<date> [more sweep dirs]
defaults:
  - override /scene: seed
  - override /geometry: square
  - override /particles: lattice
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

geometry:
  length: 6.0
scene:
  width: 0.0282843
t_end: 0.2
output:
  every: 250
  plot: false
# a timing study: every run pays its own build and spectrum check (a discretization cached by
# another study would hide them)
cache:
  enabled: false

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/speed_vs_error/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      +method: fd5,fd9,sph_gauss,sph_cubic,sph_wendland,rbf_ge,rbf_imq,mls_s3,mls_s4,rbf_phs
      particles.spacing: 0.04,0.03,0.025,0.02

# Parallel sweeps on this machine: joblib (loky processes), one job per core.
#   python -m sphpf.run -m hydra/launcher=local <sweep>
# Loky gives each worker NUMBA_NUM_THREADS = cores / n_jobs (unless the parent sets it), so
# jobs x threads never exceeds the cores; n_jobs: -1 is one job per core.
defaults:
  - joblib

n_jobs: -1

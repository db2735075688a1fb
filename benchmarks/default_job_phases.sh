#!/usr/bin/env bash
# Issue 10's phase table of the default job, from the repository root on an idle machine:
#   bash benchmarks/default_job_phases.sh OUT_DIR
# (1) empty Numba and discretization caches (a fresh clone), (2) Numba warm, discretization
# cache off, (3) both warm with model.theta0=45; then the full-domain run (narrow_band=off,
# the default job before the band): (4) Numba warm, discretization cache off, (5) float32
# weights (cache warm), (6) float64 again.
# Each run's build / spectrum / loop seconds are in its result.nc attributes; the total
# wall time of each command goes to OUT_DIR/phases.txt.
set -u
out=$(realpath -m "${1:?usage: default_job_phases.sh OUT_DIR}")
python=${PYTHON:-.venv/bin/python}
mkdir -p "$out"
numba_cache=$(mktemp -d)
discretization_cache=$(mktemp -d)
phase() {  # name, overrides...
  name=$1; shift
  start=$(date +%s.%N)
  NUMBA_CACHE_DIR=$numba_cache $python -m sphpf.run hydra.run.dir="$out/$name" \
      cache.dir="$discretization_cache" "$@" > "$out/$name.log" 2>&1
  rc=$?
  echo "$name rc=$rc wall=$(echo "$(date +%s.%N) - $start" | bc) s" >> "$out/phases.txt"
}
phase cold
phase warm_numba cache.enabled=false
phase warm_both model.theta0=45
phase full_warm_numba narrow_band=off cache.enabled=false
phase full_float32 narrow_band=off solver.weights=float32
phase full_float64 narrow_band=off

# A sweep that outgrows one machine, on a SLURM cluster, unchanged:
#   pip install -e '.[cluster]'
#   python -m sphpf.run -m hydra/launcher=slurm +experiment=kernels hydra.launcher.partition=<name>
# Each job gets cpus_per_task cores and as many Numba threads (NUMBA_NUM_THREADS below).
defaults:
  - submitit_slurm

timeout_min: 120
cpus_per_task: 4
mem_gb: 8
tasks_per_node: 1
nodes: 1
setup:
  - export NUMBA_NUM_THREADS=${hydra.launcher.cpus_per_task}

defaults:
  - base_output
  - _self_
every: 100   # steps between recorded diagnostics
snapshots: 5 # psi/T fields kept, evenly spread over the records (the last included)
plot: true   # PNG beside result.nc where the scene has a figure
checkpoint_every: 500  # steps between checkpoints of a time loop (last two kept; also on SIGTERM); null: none

defaults:
  - base_output
  - _self_
every: 100   # steps between recorded diagnostics
plot: true   # PNG beside result.nc where the scene has a figure

# The 1D bar [0, length] of the paper's Eqs. 96-98 (sphpf.geometry.shapes.bar).
defaults:
  - base_bar
  - _self_
name: bar
length: 50.0
mesh_size: null      # element size for particles=mesh; null: particles.spacing

# The cube [x0, x0 + L]^3 (sphpf.geometry.solids.box): a 3D run; the dimension follows from it.
defaults:
  - base_box
  - _self_
name: box
length: 1.0              # side L
origin: [0.0, 0.0, 0.0]  # lower corner (x0, y0, z0)
mesh_size: null          # tetrahedron size for particles=mesh; null: particles.spacing

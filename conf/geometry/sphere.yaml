# The ball |x - centre| <= radius (sphpf.geometry.solids.sphere): a 3D run.
defaults:
  - base_sphere
  - _self_
name: sphere
radius: 1.0              # R
centre: [0.0, 0.0, 0.0]
mesh_size: null          # tetrahedron size for particles=mesh; null: particles.spacing

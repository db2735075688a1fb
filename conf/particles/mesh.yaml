# Vertices of a gmsh triangulation (paper Fig. 7b), lumped-area volumes. The element size is
# geometry.mesh_size, or particles.spacing when that is null (null: the scene's default).
defaults:
  - base_particles
  - _self_
distribution: mesh
n: 81             # unused (structured square scenes only)
spacing: null
jitter: 0.0       # unused: mesh vertices are not jittered
seed: ${seed}
structured: false # true: transfinite (structured) mesh, square only

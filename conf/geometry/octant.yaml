# [0, L] x [0, W]^2 whose three faces at the origin are symmetry planes (sphpf.geometry.solids.octant):
# one octant of a field symmetric in x, y and z, for dendrites grown from the corner. A 3D run.
defaults:
  - base_octant
  - _self_
name: octant
length: 1.0          # side L (along x)
width: null          # extent W in y and z; null: length (the cube)
mesh_size: null      # tetrahedron size for particles=mesh; null: particles.spacing

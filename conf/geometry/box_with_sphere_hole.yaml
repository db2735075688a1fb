# A cube with a spherical cavity (sphpf.geometry.solids.box_with_sphere_hole): a 3D run.
defaults:
  - base_box_with_sphere_hole
  - _self_
name: box_with_sphere_hole
length: 2.0                 # side L
origin: [-1.0, -1.0, -1.0]  # lower corner
hole_radius: 0.25
hole_centre: null           # null: the box's centre
mesh_size: null             # tetrahedron size for particles=mesh; null: particles.spacing

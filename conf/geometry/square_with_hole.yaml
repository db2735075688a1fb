# The 6 x 6 square with a circular obstacle (paper Fig. 26; sphpf.geometry.shapes.square_with_hole).
defaults:
  - base_square_with_hole
  - _self_
name: square_with_hole
length: 6.0
origin: [0.0, 0.0]
hole_radius: 0.5
hole_centre: null    # null: the square's centre; the hole must lie strictly inside
mesh_size: null      # element size for particles=mesh; null: particles.spacing

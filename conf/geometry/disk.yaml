# The disk |x - centre| <= radius (sphpf.geometry.shapes.disk), centred in the 6 x 6 box.
defaults:
  - base_disk
  - _self_
name: disk
radius: 3.0          # R
centre: [3.0, 3.0]
mesh_size: null      # element size for particles=mesh; null: particles.spacing

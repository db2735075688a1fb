# The square [x0, x0 + length] x [y0, y0 + length] (sphpf.geometry.shapes.square); [0, 6]^2 is the
# paper's dendrite box.
defaults:
  - base_square
  - _self_
name: square
length: 6.0          # side L
origin: [0.0, 0.0]   # lower-left corner (x0, y0)
mesh_size: null      # element size for particles=mesh; null: particles.spacing

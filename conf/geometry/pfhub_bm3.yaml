# PFHub benchmark 3's domain: the square [0, 960]^2 (a square geometry; scene=pfhub_bm3 picks
# it). A reduced case: geometry.length=48.
defaults:
  - base_square
  - _self_
name: square
length: 960.0        # side L (PFHub: 960 units of W0)
origin: [0.0, 0.0]   # the seed sits on this corner
mesh_size: null      # element size for particles=mesh; null: particles.spacing

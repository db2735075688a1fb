# +plot=particles: particles.png beside result.nc, domain particles, ghosts and their
# normals (paper Figs. 5-6), for scenes on a geometry (scene=heat).
defaults:
  - base_plot
  - _self_
particles: true

# A closed spline outline with an irregular spline cavity (paper Figs. 30-31;
# sphpf.geometry.shapes.spline_with_cavity). Periodic cubic splines through the control points
# (chord-length parameter), either orientation; the cavity must lie strictly inside.
defaults:
  - base_spline_with_cavity
  - _self_
name: spline_with_cavity
outline: [[5.84, 3.0], [4.94, 4.12], [4.09, 4.89], [3.0, 5.67], [1.71, 5.23], [0.87, 4.23],
          [0.94, 3.0], [0.69, 1.67], [1.64, 0.64], [3.0, 0.77], [4.16, 0.99], [5.12, 1.78]]
cavity: [[4.04, 2.9], [3.75, 3.45], [3.2, 3.47], [2.72, 3.56], [2.15, 3.24], [2.34, 2.62],
         [2.76, 2.3], [3.23, 2.16], [3.71, 2.39]]   # null: no cavity
mesh_size: null      # element size for particles=mesh; null: particles.spacing

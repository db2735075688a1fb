# @package _global_
# Method fd9: the finite-difference baseline with the 9-point Laplacian (square only).
defaults:
  - override /solver: fd
solver:
  laplacian: 9

# @package _global_
# Method fd5: the finite-difference baseline with the 5-point Laplacian (square only).
defaults:
  - override /solver: fd
solver:
  laplacian: 5

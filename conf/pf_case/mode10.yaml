# @package _global_
# ten-fold anisotropy
model:
  mode: 10

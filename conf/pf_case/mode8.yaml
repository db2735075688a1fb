# @package _global_
# eight-fold anisotropy
model:
  mode: 8

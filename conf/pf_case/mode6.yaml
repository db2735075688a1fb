# @package _global_
# six-fold anisotropy
model:
  mode: 6

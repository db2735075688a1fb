# @package _global_
# a warmer melt
model:
  undercooling: 0.8

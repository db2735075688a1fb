# @package _global_
# a steeper driving force
model:
  gamma0: 10.0

# @package _global_
# a gentler driving force
model:
  gamma0: 8.0

# @package _global_
# a colder melt
model:
  undercooling: 1.1

# @package _global_
# less latent heat
model:
  latent_heat: 1.6

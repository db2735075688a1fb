# @package _global_
# more latent heat
model:
  latent_heat: 2.0

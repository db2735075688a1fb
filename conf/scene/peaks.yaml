# Paper section 4.1: the peaks function and its first derivatives on [-3, 3]^2.
# Interpolants only: no time loop. Resolution: particles.n per side.
defaults:
  - base_peaks
  - override /particles@_global_.particles: lattice  # the scene builds its own structured particles
  - _self_
name: peaks
half_width: 3.0

# Paper section 4.1: the peaks function and its first derivatives on [-3, 3]^2.
# Interpolants only: no time loop. Resolution: particles.n per side.
defaults:
  - base_peaks
  - _self_
name: peaks
half_width: 3.0

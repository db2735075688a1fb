# A planar front with small random perturbations (paper Fig. 31).
defaults:
  - base_planar
  - override /narrow_band@_global_.narrow_band: dendrite  # psi on the band: conf/scene/seed.yaml
  - _self_
name: planar
height: 0.3       # mean front position above the bottom of the domain
amplitude: 0.02   # amplitude of the random perturbation
modes: 12         # random Fourier modes along the front
seed: ${seed}
width: 0.0
dt_safety: 0.9

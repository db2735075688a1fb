# @package _global_
# The narrow band on the speed-against-error front (issue 28): study speed_vs_error's
# dendrite (one seed at the centre of [0, 6]^2, lattice particles, the tanh seed, dt = auto,
# to t = 0.2, tip(0.2) against the converged 2.1062, each run paying its own build) with psi
# on the lattice band of narrow_band=dendrite (U on the band, the isotropic MLS-S4 stencil)
# at 0.02, 0.015, 0.0125 and 0.01 over MLS-S4 and RBF-GE (gamma 0.01) heat particles at
# 0.04 (a band coarser than 0.02 is refused: it needs 2 nodes per interface width and a
# half width past the rebuild margin plus a stencil). The report's resolution is the band's
# spacing, so each curve sits beside the full-domain runs of speed_vs_error (or of
# speed_vs_error_integrators) at the same psi spacing: give both sweep directories.
#   python -m sphpf.run +experiment=speed_vs_error_bands
#   python -m sphpf.run +experiment=speed_vs_error_bands narrow_band=gauss particles=mesh \
#       narrow_band.spacing=null narrow_band.gauss_degree=2,4   # the Gauss band (0.0151, 0.0107)
#   python reports/speed_vs_error_bands.py multirun/speed_vs_error_bands/<date> \
#       [multirun/speed_vs_error_bands/<gauss date>] multirun/speed_vs_error_integrators/<date>
defaults:
  - speed_vs_error
  - _self_

hydra:
  sweep:
    dir: multirun/speed_vs_error_bands/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      narrow_band: dendrite
      +method: mls_s4,rbf_ge
      particles.spacing: 0.04
      narrow_band.spacing: 0.02,0.015,0.0125,0.01

# PFHub benchmark 3's converged band (scene=pfhub_bm3 picks it): phi and U on band lattice
# nodes at 0.8 W0 with the isotropic stencil (narrow_band=fine_heat_isotropic), within 0.16 %
# (tip) of band 0.6 W0 (docs: scene pfhub_bm3).
defaults:
  - fine_heat_isotropic
  - _self_
spacing: 0.8

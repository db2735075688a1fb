# PFHub benchmark 3's heat particles (scene=pfhub_bm3 picks them): a square lattice at 2.4 W0,
# within 0.2 % (tip) of 1.6 and 1.2 W0 under the band of narrow_band=pfhub_bm3 (docs: scene
# pfhub_bm3). particles=lattice puts back the null spacing (0.4 W0, the whole square's).
defaults:
  - lattice
  - _self_
spacing: 2.4

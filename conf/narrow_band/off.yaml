# narrow_band=off: the phase field on every domain particle (the full-domain run).
defaults:
  - base_narrow_band
  - _self_
enabled: false

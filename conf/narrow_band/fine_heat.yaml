# narrow_band=fine_heat: narrow_band=on with U (T) stepped on the band's nodes too, at the
# band's resolution (docs: The narrow band, "U on the band"); the default of scene=kr_steady_tip.
#   python -m sphpf.run scene=pfhub_bm3 narrow_band=fine_heat narrow_band.spacing=0.6 particles.spacing=1.6
defaults:
  - "on"
  - _self_
fine_heat: true

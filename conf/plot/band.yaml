# +plot=band: band.png beside result.nc, the narrow band's nodes coloured by psi at the
# snapshot times (paper Fig. 24), for dendrite runs with narrow_band=on.
defaults:
  - base_plot
  - _self_
band: true

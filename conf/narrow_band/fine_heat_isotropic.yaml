# narrow_band=fine_heat_isotropic: narrow_band=fine_heat with the isotropic band stencil
# (narrow_band.stencil=isotropic, docs: The narrow band, "Isotropic band stencil"); the default of
# scene=kr_steady_tip, where the lattice's preferred directions were the orientation error.
#   python -m sphpf.run scene=kr_steady_tip narrow_band=fine_heat_isotropic narrow_band.spacing=0.8
defaults:
  - fine_heat
  - _self_
stencil: isotropic

# One circular seed in an undercooled melt (paper sections 4.2-4.3): a dendrite with `mode` arms.
# psi on the narrow band by default (narrow_band=dendrite: band nodes at 2 x model.eps_bar = 0.02,
# the paper's spacing, over domain particles twice as coarse that carry T); narrow_band=off puts
# psi on every particle (particles.spacing null = 2 x model.eps_bar, also solver=fd's grid).
# t_end null = 0.2.
# In 3D (geometry=octant: the seed at its corner; geometry=box: at its centre or scene.centre)
# the scene runs Kobayashi's model with the cubic anisotropy on the 3D FD grid (solver=fd,
# solver.laplacian 7 or 19, narrow_band=off), on every lattice particle (solver=sph_pfm
# particles=lattice narrow_band=off) or on the 3D band (solver=sph_pfm particles=lattice
# narrow_band=fine_heat: psi and T on band nodes, T on particles twice as coarse)
# (sphpf.scenes.seed3d).
defaults:
  - base_seed
  - override /narrow_band@_global_.narrow_band: dendrite
  - _self_
name: seed
radius: 0.1       # seed radius
centre: null      # seed centre ([x, y], 3D box: [x, y, z]); null: the centre of the domain
width: 0.0        # initial interface width: 0 sharp, > 0 a tanh profile
dt_safety: 0.9    # dt=auto takes this fraction of the explicit bound

# narrow_band=on (paper section 3, Figs. 7 and 24): the phase field on a lattice band of
# spacing `spacing` around the interface, T on the domain particles everywhere (Eq. 34 to the
# band, the latent heat back conservatively). Dendrite scenes and scene=pfhub_bm3 (Karma-Rappel:
# phi in [-1, 1], the sets on (phi + 1) / 2, widths of 3.107 W0, `spacing` in W0), solver=sph_pfm.
#   python -m sphpf.run narrow_band=on particles.spacing=0.04 narrow_band.spacing=0.02
defaults:
  - base_narrow_band
  - _self_
enabled: true
half_width: 1.5      # interface widths (6.21 eps_bar each) beyond psi in (tol, 1 - tol), each side
spacing: null        # band node spacing; null: particles.spacing / 2 (gauss: null takes gauss_degree)
refinement: lattice  # band particles: lattice (a local lattice) | gauss (the Gauss points of particles=mesh's triangles; narrow_band=gauss)
coupling: transfer   # refinement=gauss: transfer (psi on the Gauss points, the latent heat back by the transposed Eq. 34 rows: conservative) | shared (the paper's shared domain particles: the mesh vertices are band points too, each its own psi and K dpsi_d)
gauss_degree: 2      # refinement=gauss: the triangles' Gauss rule degree: 1, 2, 4, 5, 6 (1, 3, 6, 7, 12 points a triangle; in 3D the tetrahedra's 1, 2, 5, 6: 1, 4, 14, 24 points); a non-null spacing picks it (spacing 0.02 on the mesh at 0.04: degree 1 with coupling=shared)
tol: 0.001           # psi in (tol, 1 - tol) is the diffuse interface
rebuild_margin: 0.5  # rebuild when the diffuse interface comes this many widths near the edge
fine_heat: false     # U on the band's nodes too (Karma-Rappel scenes): docs: The narrow band, "U on the band"
fine_heat_rkl2: false  # U on the band by RKL2 super-time-stepping where it takes fewer stages than Euler substeps (6 or more; docs: Time integration)
fine_heat_feedback: none  # 3D, with fine_heat: none | inject | average: the particles a particle spacing inside the active set take the band's U (its node's, or its trilinear hat's mean) after each heat step (two-way coupling; docs: The narrow band, "In 3D")
fine_heat_ring: trilinear  # 3D, with fine_heat: U to the band's ring from the particles by trilinear | tricubic rows (docs: The narrow band, "In 3D")
stencil: plain       # plain (the kernel's weights) | isotropic (docs: The narrow band, "Isotropic band stencil"); in 3D also fourth | isotropic_lap4 | isotropic_lap4_sextic (docs: The narrow band, "In 3D")
psi_dt_safety: null  # psi's step as a fraction of its band bound (null: scene.dt_safety); smaller: psi substeps
kernel: null         # the band stencil's family (null: the run's kernel; e.g. mls_s4), at its own h and degree

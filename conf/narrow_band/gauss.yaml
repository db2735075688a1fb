# narrow_band=gauss (paper section 3, Fig. 7 c-d): psi on the Gauss points of the triangles of
# particles=mesh (refinement=gauss, the rule of degree gauss_degree: 3 points a triangle at 2,
# mean spacing 0.0151 on the disk's mesh at 0.04), MLS-S4 interpolants built for the points new
# to the band at each rebuild, T on the mesh vertices (docs: The narrow band, "The Gauss band").
#   python -m sphpf.run narrow_band=gauss
#   python -m sphpf.run narrow_band=gauss narrow_band.gauss_degree=1 narrow_band.kernel=rbf_ge
#   python -m sphpf.run narrow_band=gauss narrow_band.coupling=shared narrow_band.spacing=0.02  # degree 1 and the vertices: 0.0214
#   python -m sphpf.run narrow_band=gauss narrow_band.coupling=shared narrow_band.spacing=0.02 narrow_band.fine_heat=true  # U on the band too
#   python -m sphpf.run scene=seed geometry=octant geometry.length=1.6 t_end=0.1 particles=mesh particles.spacing=0.04 kernel=mls_s4 narrow_band=gauss narrow_band.coupling=shared narrow_band.gauss_degree=1 narrow_band.fine_heat=true  # 3D: the tetrahedra's Gauss points (docs: The narrow band, "The Gauss band in 3D")
defaults:
  - "on"
  - _self_
refinement: gauss
kernel: mls_s4

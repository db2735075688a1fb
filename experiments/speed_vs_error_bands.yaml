# @package _global_
# The narrow bands on the speed-against-error front (issue 28): study speed_vs_error's
# dendrite (one seed at the centre of [0, 6]^2, lattice particles, the tanh seed, dt = auto,
# to t = 0.2, tip(0.2) against the converged 2.1062, each run paying its own build) with psi
# on the lattice band of narrow_band=dendrite (U on the band), the band's stencil of the
# run's own family (narrow_band.kernel = null: +method's kernel on the band and on the heat
# particles), plain and isotropic, the band at half the domain particles' spacing
# (narrow_band.spacing = null): 0.02, 0.015 and 0.01 over 0.04, 0.03 and 0.02. The further
# commands put the domain at 3x the band, the band at 0.03 (its half width raised to 2
# interface widths: at 1.5 it is refused, the rebuild margin plus a stencil radius of 2.5-3
# spacings needing 1.71-1.95), the other families, and the Gauss band (narrow_band=gauss:
# psi on the Gauss points of particles=mesh's triangles, degree 2 and 4: mean spacing 0.0151
# and 0.0107 on the mesh at 0.04). The report's resolution is the band's spacing; give the
# full-domain sweeps of speed_vs_error too (reports/speed_vs_error.py computes the front
# over every run given):
#   python -m sphpf.run +experiment=speed_vs_error_bands
#   python -m sphpf.run +experiment=speed_vs_error_bands narrow_band.spacing=0.02 particles.spacing=0.06
#   python -m sphpf.run +experiment=speed_vs_error_bands narrow_band.spacing=0.015 particles.spacing=0.045
#   python -m sphpf.run +experiment=speed_vs_error_bands narrow_band.spacing=0.01 particles.spacing=0.03
#   python -m sphpf.run +experiment=speed_vs_error_bands narrow_band.spacing=0.03 particles.spacing=0.06,0.09 narrow_band.half_width=2
#   python -m sphpf.run +experiment=speed_vs_error_bands narrow_band.stencil=isotropic particles.spacing=0.04,0.03 \
#       +method=sph_gauss,sph_cubic,sph_wendland,rbf_ge,rbf_imq,mls_s3,rbf_phs   # every family on the band
#   python -m sphpf.run +experiment=speed_vs_error_bands narrow_band=gauss particles=mesh \
#       narrow_band.spacing=null narrow_band.stencil=plain narrow_band.gauss_degree=2,4 \
#       +method=mls_s4,rbf_ge particles.spacing=0.04   # (0.03: degree 2's mean spacing 0.0114)
#   python reports/speed_vs_error.py multirun/speed_vs_error/<date> [...] multirun/speed_vs_error_bands/<date> [...]
defaults:
  - speed_vs_error
  - _self_

narrow_band:
  kernel: null  # the band's stencil of the run's own family (narrow_band=dendrite's is MLS-S4's)

hydra:
  sweep:
    dir: multirun/speed_vs_error_bands/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      narrow_band: dendrite
      +method: mls_s4
      narrow_band.stencil: plain,isotropic
      particles.spacing: 0.04,0.03,0.02

# @package _global_
# The narrow band study on the paper's own band (section 3, Fig. 7 c-d; narrow_band=gauss):
# psi on the Gauss points of the disk mesh's triangles (degree 2: 3 points a triangle, mean
# spacing 0.0151 on the mesh at 0.04), T on the mesh vertices at 0.04 (RBF-GE, the default
# job's kernel), the section 4.3 case (model.mode = 4) to t = 0.2: the band's interpolant
# family (narrow_band.kernel) MLS-S4, RBF-GE and RBF-PHS, theta0 = 0 and 45 degrees, the
# default job's sharp seed and the orientation studies' tanh seed (12 runs, one thread: 40-85 s
# each with MLS-S4 or RBF-GE rows, 130-390 s with RBF-PHS's, on a 2-core machine at load
# 2-9). The second command adds Fig. 24's picture: one mode-6 run with the band's snapshots.
# reports/narrow_band.py sets them beside the lattice band's study (experiments/
# narrow_band.yaml) and the converged FD tip 2.1062.
#   python -m sphpf.run +experiment=narrow_band_gauss
#   python -m sphpf.run +experiment=narrow_band_gauss model.mode=6 narrow_band.kernel=mls_s4 model.theta0=0 scene.width=0
#   python -m sphpf.run +experiment=narrow_band_gauss narrow_band.coupling=shared narrow_band.spacing=0.02 narrow_band.half_width=1.6 scene.width=0.0282843
#     (issue 28's shared band at 0.02: degree 1 and the mesh vertices, mean spacing 0.0214; the
#     tanh seed only, the command line's scene.width replacing the sweep's; 6 runs, 17-71 s
#     each; docs: The narrow band, "The shared band at 0.02")
#   python -m sphpf.run +experiment=narrow_band_gauss narrow_band.coupling=shared narrow_band.spacing=0.02 narrow_band.half_width=1.6 narrow_band.fine_heat=true solver.integrator=ssprk3 scene.width=0.0282843
#     (issue 28's criterion A: the shared band at 0.02 with U on the band, psi's time error
#     taken out by ssprk3; MLS-S4, RBF-GE and RBF-PHS within 1.5 % of 2.1062 at 0 and 45 deg,
#     45 vs 0 below 0.25 %; 6 runs, 40-100 s each; docs: The narrow band, "U on the Gauss band";
#     its own report, committed in reports/results/narrow_band_gauss:
#     python reports/narrow_band.py multirun/narrow_band_gauss/<date> --out reports/results/narrow_band_gauss)
#   python reports/narrow_band.py multirun/narrow_band/<date> multirun/narrow_band_gauss/<date> multirun/narrow_band_gauss/<date of the mode-6 run> [--full DIR ...]
defaults:
  - override /scene: seed
  - override /geometry: disk
  - override /particles: mesh
  - override /narrow_band: gauss

particles:
  spacing: 0.04
t_end: 0.2
output:
  every: 100
  snapshots: 6   # Fig. 24's panels: the band at six times

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/narrow_band_gauss/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      model.mode: 4
      narrow_band.kernel: rbf_ge,mls_s4,rbf_phs
      scene.width: 0.0282843,0  # the orientation studies' tanh seed, and the default job's sharp
      model.theta0: 0,45

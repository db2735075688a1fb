# @package _global_
# Paper section 4.2, Figs. 14-18: every kernel family (default shape parameter, gamma 0.01) on
# the dendrite at anisotropy modes 4 and 6: one seed at the centre of [0, 6]^2, lattice particles
# at the paper's spacing 0.02, the tanh seed of the converged FD reference, dt = auto, to
# t = 0.2 (the arms reach the walls near t = 0.29). Mode 4 at theta0 = 0 is compared with the
# converged tip 2.1062 (benchmarks/results/fd_study.md); every run records its arm count.
# The paper found: MLS-S3 and MLS-S4 agree (Fig. 14); SPH-GE and SPH-W agree qualitatively with
# some variation in the branches (Fig. 15); RBF-GE and MLS-S4 agree closely at modes 4 and 6
# (Figs. 16-17); SPH-W varies more from them (Fig. 18).
#   python -m sphpf.run +experiment=kernels
#   python reports/kernels.py multirun/kernels/<date>
defaults:
  - override /scene: seed
  - override /geometry: square
  - override /particles: lattice
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

geometry:
  length: 6.0
particles:
  spacing: 0.02
scene:
  width: 0.0282843
t_end: 0.2
output:
  every: 250

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/kernels/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: rbf_ge,mls_s4,mls_s3,rbf_imq,sph_gauss,sph_cubic,sph_wendland,rbf_phs
      model.mode: 4,6

# @package _global_
# Paper section 4.4, Figs. 30-31: the closed spline domain with an irregular cavity, mesh
# particles at spacing 0.02, RBF-GE (gamma 0.01), 6-armed dendrites (mode 6, gamma0 9): 7 seeds
# scattered at random with random orientations (scene=multi_seed, whose default count is the
# paper's 7; Fig. 30), and a planar front with small random perturbations (scene=planar,
# Fig. 31). dt = auto, to t = 0.3.
# The paper found: the dendrites compete and grow primary and secondary arms around the cavity
# (Fig. 30); the perturbed planar front goes unstable (Mullins-Sekerka) into dendritic fingers
# that compete and split (Fig. 31).
#   python -m sphpf.run +experiment=irregular_domain
#   python reports/irregular_domain.py multirun/irregular_domain/<date>
defaults:
  - override /scene: multi_seed
  - override /geometry: spline_with_cavity
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

particles:
  spacing: 0.02
model:
  mode: 6
  gamma0: 9.0
t_end: 0.3
output:
  every: 250

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/irregular_domain/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      scene: multi_seed,planar

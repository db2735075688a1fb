# @package _global_
# Paper section 4.4, Fig. 25: the phase-field parameters. One seed at the centre of the disk of
# radius 3, mesh particles at spacing 0.02, RBF-GE (gamma 0.01), theta0 = 12 degrees, dt =
# auto, to t = 0.2. One factor at a time around the base case (mode 4, gamma0 9, latent heat
# K 1.8, undercooling 1; the paper's section 4.4 parameters): the anisotropy mode 6, 8, 10, the
# driving-force steepness gamma0 8 and 10, K 1.6 and 2.0, the undercooling 0.8, 0.9 and 1.1
# (11 runs, one per conf/pf_case file; a new case is one more file there).
# The paper found: `mode` arms for every mode 4-10; a smaller gamma0 raises the surface tension
# and suppresses side branches (and gamma0 = 10 widens the interface over 8); a larger K slows
# the solidification; a larger undercooling speeds it up, with more aggressive side branches.
#   python -m sphpf.run +experiment=pf_parameters
#   python reports/pf_parameters.py multirun/pf_parameters/<date>
defaults:
  - _self_
  # after _self_: a case's value wins over the base values below (a swept +pf_case would be
  # merged before this file, and gamma0 9 would win over gamma0_8)
  - /pf_case: base
  - override /scene: seed
  - override /geometry: disk
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

particles:
  spacing: 0.02
model:
  theta0: 12.0
  gamma0: 9.0
t_end: 0.2
output:
  every: 250

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/pf_parameters/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      pf_case: base,mode6,mode8,mode10,gamma0_8,gamma0_10,latent_heat_1p6,latent_heat_2p0,undercooling_0p8,undercooling_0p9,undercooling_1p1

# @package _global_
# Paper section 4.4, Fig. 25: the phase-field parameters. One seed at the centre of the disk of
# radius 3, mesh particles at spacing 0.02, RBF-GE (gamma 0.01), theta0 = 12 degrees, the paper's
# section 4.4 parameters (gamma0 9), dt = auto, to t = 0.2; swept: the anisotropy mode 4-10, the
# driving-force steepness gamma0 8-10 and the latent heat K 1.6-2.0 (36 runs). The undercooling
# is one more axis on the command line (it replaces nothing else of the sweep):
#   python -m sphpf.run +experiment=pf_parameters model.mode=4 model.gamma0=9.0 model.latent_heat=1.8 model.undercooling=0.8,0.9,1.0,1.1
# The paper found: `mode` arms for every mode 4-10; a smaller gamma0 raises the surface tension
# and suppresses side branches (and gamma0 = 10 widens the interface over 8); a larger K slows
# the solidification; a larger undercooling speeds it up, with more aggressive side branches.
#   python -m sphpf.run +experiment=pf_parameters
#   python reports/pf_parameters.py multirun/pf_parameters/<date>
defaults:
  - override /scene: seed
  - override /geometry: disk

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
      model.mode: 4,6,8,10
      model.gamma0: 8.0,9.0,10.0
      model.latent_heat: 1.6,1.8,2.0

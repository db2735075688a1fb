# @package _global_
# Paper section 4.3, Fig. 23: the particle distribution and the dendrite's symmetry. One seed at
# the centre of the disk of radius 3, RBF-GE (gamma 0.01), spacing 0.02, modes 4 and 6, on lattice
# particles (clipped to the disk), mesh particles (a gmsh triangulation) and relaxed uniform
# random particles (particles=relaxed: random points after 10 iterations of pair repulsion;
# unrelaxed ones carry modes that grow at any dt and are refused). dt = auto, to t = 0.2.
# The paper found: on random particles the 4 (or 6) main arms grow but the dendrite, its side
# branches above all, loses its symmetry (Fig. 23); structured particles keep it (Fig. 21).
#   python -m sphpf.run +experiment=particle_distribution
#   python reports/particle_distribution.py multirun/particle_distribution/<date>
defaults:
  - override /scene: seed
  - override /geometry: disk
  - override /narrow_band: "off"  # the paper's studies: psi on every particle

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
    dir: multirun/particle_distribution/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      particles: lattice,mesh,relaxed
      model.mode: 4,6

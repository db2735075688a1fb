# dT/dt = D lap T with zero-flux walls (ghost particles, boundary.ghosts) on any geometry=
# and particles=; forward Euler, dt=auto (dt_safety x the bound of the operator itself) or a
# dt under the bound. Initial fields: mode (the geometry's: mode_square or mode_disk),
# mode_square (geometry=square, decays as exp(-2 pi^2 D t / L^2)), mode_disk (geometry=disk, J0(k r), k R = 3.8317, decays as
# exp(-k^2 D t)), random (smooth noise in [0, 1]). Default t_end: the modes' 1/e time.
# Default spacing: the bounding box's largest side / 30 (particles.spacing).
defaults:
  - base_heat
  - _self_
name: heat
diffusivity: 1.0        # D
initial: mode           # mode (the geometry's exact mode) | mode_square | mode_disk | random
seed: ${seed}           # random initial field
modes: 3                # random: Fourier modes per axis
snapshots: 11           # recorded fields, equally spaced in [0, t_end]
dt_safety: 0.9          # dt=auto takes this fraction of the explicit bound
allow_growing: false    # true: run even if the operator has modes that grow at any dt
conservative: false     # volume-symmetrized fluxes: V^T L = 0, the mean is conserved exactly

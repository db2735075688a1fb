# Paper Eqs. 96-98: f_t = D f_xx on a bar [0, L], f(0) = 1, zero flux at L, f(x, 0) = 0.
# Heat equation alone. Default spacing 0.5 (particles.spacing), default dt 1 for the
# implicit scheme (the paper's), dt=auto for the explicit one; t_end = last snapshot.
defaults:
  - base_diffusion_1d
  - override /particles@_global_.particles: lattice  # the scene builds its own structured particles
  - _self_
name: diffusion_1d
length: 50.0
diffusivity: 1.0
left_value: 1.0
scheme: implicit        # implicit (backward Euler) | explicit (forward Euler)
boundary: mirror        # zero flux at L: mirror ghosts | parent (one ghost with the boundary value, Eq. 90)
snapshot_times: [0.0, 10.0, 50.0, 100.0, 200.0, 500.0]
dt_safety: 0.9          # dt=auto takes this fraction of the explicit bound

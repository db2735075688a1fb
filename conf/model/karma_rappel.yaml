# Karma & Rappel's (1998) quantitative model of a pure undercooled melt in PFHub benchmark 3's
# form (sphpf/models/karma_rappel.py, equations KR1-KR5): phi in [-1, 1] (solid +1),
# U = (T - T_m) / (L / c_p); tau(n) dphi/dt = [phi - lambda U (1 - phi^2)] (1 - phi^2)
# + div(W^2 grad phi) + anisotropy terms, dU/dt = D lap U + dphi/dt / 2,
# lambda = D tau0 / (0.6267 W0^2). Defaults: PFHub benchmark 3's table.
defaults:
  - base_karma_rappel
  - _self_
name: karma_rappel
W0: 1.0            # W_0, interface width (KR1)
tau0: 1.0          # tau_0, relaxation time: tau(n) = tau0 a(n)^2 (KR1)
eps4: 0.05         # eps_4, anisotropy strength: a(n) = 1 + eps4 cos(mode (theta - theta0))
mode: 4            # m, rotational symmetry order (KR1)
theta0: 0.0        # theta_0, offset angle to the x axis, degrees (KR1)
diffusivity: 10.0  # D, thermal diffusion constant (KR4)
undercooling: -0.3 # Delta: U(t = 0) everywhere (negative: below melting)
# dt auto: 0.9 x the explicit bound of the solver's operators; the top-level dt overrides it.
dt: auto

# Kobayashi's phase-field model of a pure undercooled melt (paper section 2.1, Eqs. 23-33),
# with the paper's section 4.3 parameters. Heat equation in Kobayashi's reading (DESIGN note 1):
# dT/dt = div(k grad T) + latent_heat dpsi/dt, k from Eq. 32; T_eq = 1, melt at 1 - undercooling.
defaults:
  - base_kobayashi
  - _self_
name: kobayashi
tau: 0.0003             # tau, relaxation time (Eq. 29)
eps_bar: 0.01           # d_0, mean gradient-energy coefficient (Eq. 26)
delta: 0.02             # A, anisotropy strength (Eq. 26)
mode: 4                 # beta (Kobayashi's j), anisotropy mode (Eq. 26); 4 only in 3D (cubic)
theta0: 0.0             # theta_0, preferred orientation to the x axis, degrees (Eq. 26); in 3D the crystal's turn about z
alpha: 0.9              # alpha, driving-force amplitude (Eq. 25)
gamma0: 10.0            # gamma_o, driving-force steepness (Eq. 25)
latent_heat: 1.8        # Kobayashi's K, dimensionless latent heat (Eq. 31, note 1)
conductivity_liquid: 1.0  # K_l (Eq. 32)
conductivity_solid: 1.0   # K_s (Eq. 32)
undercooling: 1.0       # Delta: the melt starts at T = 1 - undercooling
# The paper's time step is 1e-4 (FD at spacing 0.02); the particle operators' explicit bounds
# are lower (DESIGN note 8), so the default is auto: 0.9 x the bound from the actual weights.
# The top-level dt (a number or auto) overrides it.
dt: auto

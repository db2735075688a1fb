# @package _global_
# Paper section 4.1, Eqs. 96-98, Fig. 12: f_t = f_xx on a bar of length 50 (f(0) = 1, zero flux
# at 50, dx = 0.5), backward Euler at dt = 1 as in the paper, every kernel family, with the
# wall ghosts mirrored (default) or as Eq. 90 prints them (one ghost with the parent's value);
# each run is compared with the exact series and with 3-point FD on the same time scheme.
# The paper found (RBF-GE, gamma 0.01): "excellent agreement" of the meshfree and FD profiles at
# every time (Fig. 12); on a lattice Brookshaw's Eq. 22 reduces to central differences.
#   python -m sphpf.run +experiment=diffusion_1d
#   python reports/diffusion_1d.py multirun/diffusion_1d/<date>
defaults:
  - override /scene: diffusion_1d

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/diffusion_1d/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      kernel: rbf_ge,rbf_imq,mls_s3,mls_s4,sph_gauss,sph_cubic,sph_wendland,rbf_phs
      scene.boundary: mirror,parent

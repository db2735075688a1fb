# The steady tip of a 2D Karma-Rappel dendrite against sharp-interface theory (Karma & Rappel,
# Phys. Rev. E 57, 4323, 1998): eps4 = 0.05, Delta = 0.55, D = 2 (lambda = 3.19), theory
# V d0 / D = 0.0170 and R = 2 D P / V = 8.37 W0 (P = 0.2569). A quarter seed at the corner of
# a 400 W0 box (geometry=kr_steady_tip), phi and U on the narrow band (spacing null: 0.4 W0;
# narrow_band=fine_heat_isotropic: U on the band, the isotropic band stencil), U on particles
# (spacing null: 1.6 W0) everywhere, MLS-S4 (kernel=mls_s4), to t = 2000 tau0 (t_end null);
# model.theta0 0 or 45.
#   python -m sphpf.run scene=kr_steady_tip narrow_band.spacing=0.8 model.theta0=45
# Records: tip_position, tip_radius (parabola fit), tip_velocity against time, and the
# steady values (steady_velocity_d0_over_D, ...). The study: +experiment=kr_steady_tip.
# In 3D, on the FD grid (cells of particles.spacing, null: 0.8 W0) of the octant, a sphere seed
# at its corner; records tip_phi0 / tip_phi05 along x and tip_velocity (sphpf.scenes.kr_steady_tip3d):
#   python -m sphpf.run scene=kr_steady_tip geometry=octant geometry.length=100 solver=fd
#     solver.laplacian=19 narrow_band=off
# or on the octant's lattice particles (MLS-S4, every particle stepped, sphpf.solvers.sph_pfm3d):
#   python -m sphpf.run scene=kr_steady_tip geometry=octant geometry.length=16 scene.radius=5
#     solver=sph_pfm narrow_band=off t_end=10 scene.velocity_window=4 scene.record_interval=1
defaults:
  - base_kr_steady_tip
  - override /model@_global_.model: karma_rappel_1998
  - override /geometry@_global_.geometry: kr_steady_tip
  - override /particles@_global_.particles: lattice
  - override /kernel@_global_.kernel: mls_s4
  - override /narrow_band@_global_.narrow_band: fine_heat_isotropic
  - _self_
name: kr_steady_tip
radius: 8.0             # seed radius (phi = 0 on it), centred on the corner (0, 0)
dt_safety: 0.9          # dt=auto takes this fraction of the explicit bound
record_interval: 5.0    # tau0 between records
velocity_window: 100.0  # tau0 of tip positions behind each tip velocity (a line's slope)
fit_depth: 4.0          # W0 behind the tip that the parabola fit of the tip radius reads

# narrow_band=dendrite: the band the dendrite scenes' accuracy was measured with (docs:
# The narrow band): U on the band (fine_heat), the isotropic band stencil, built from MLS-S4's
# weights whatever kernel= builds the domain particles' heat operator. On the disk (section 4.3
# case, band 0.02 on domain particles 0.04 or 0.06) it is within 1.3 % of the default job in
# tip and solid fraction at t = 0.1 and 0.2, and 0.09 % between theta0 = 0 and 45 (tanh seed).
#   python -m sphpf.run narrow_band=dendrite particles.spacing=0.04 narrow_band.spacing=0.02
defaults:
  - fine_heat_isotropic
  - _self_
kernel: mls_s4

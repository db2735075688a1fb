# @package _global_
# The Karma-Rappel steady tip against sharp-interface theory (scene=kr_steady_tip: Delta =
# 0.55, D = 2, eps4 = 0.05; theory V d0 / D = 0.0170, R = 8.37 W0): band spacing 0.4, 0.6 and
# 0.8 W0, theta0 = 0 and 45 degrees, U on the band (narrow_band.fine_heat) and the isotropic
# band stencil (narrow_band.stencil, the scene's default) over heat particles at 1.6 W0, the
# 400 W0 box, to t = 2000 (6 runs; band 0.4 W0 about 18 minutes each on 2 cores). Checks of
# what the grid does not show, in their own sweep directories: the box (600 W0 at band 0.8),
# U on the domain particles only (fine_heat=false) and the plain stencil:
#   python -m sphpf.run +experiment=kr_steady_tip
#   python -m sphpf.run +experiment=kr_steady_tip narrow_band.spacing=0.8 model.theta0=0 geometry.length=600
#   python -m sphpf.run +experiment=kr_steady_tip narrow_band.spacing=0.8 model.theta0=0,45 narrow_band.fine_heat=false
#   python -m sphpf.run +experiment=kr_steady_tip narrow_band.spacing=0.8 model.theta0=0,45 narrow_band.stencil=plain
#   python reports/kr_steady_tip.py multirun/kr_steady_tip/<date> [more sweep dirs]
defaults:
  - override /scene: kr_steady_tip

output:
  plot: false
narrow_band:
  fine_heat: true

hydra:
  mode: MULTIRUN
  sweep:
    dir: multirun/kr_steady_tip/${now:%Y-%m-%d_%H-%M-%S}
  sweeper:
    params:
      narrow_band.spacing: 0.4,0.6,0.8
      model.theta0: 0,45

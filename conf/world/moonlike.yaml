# @package _global_
# The default world since 2026-12-24 (issue 15): the synthetic Moon with its highlands nearer the real,
# saturated surface, seen as a camera sees it. Small craters from 1 km (not 2): the maria's N(>= 1 km) =
# 0.008 per km^2 keeps the production function's shape, the highlands' excess over it follows the equilibrium
# curve of Trask (1966), N(>= D) = 10^-1.1 D^-2 per km^2 (trn.world.scene.EQUILIBRIUM_K;
# trn.world.catalog.draw_craters), where world=synthetic draws the steeper production function at
# N(>= 1 km) = 0.035 -- a fifth of equilibrium at 2 km, a seventh at 4 km. And a quarter of the 0.8-4 km
# fractal roughness, which at low suns looks like the degraded craters the catalog does not hold
# (experiments/eval_detector_sensed/README.md measures both). Its map is map=world_sensed: the DEM shaded
# for a sun off the image axes, then a sensor's blur, noise, offset, gamma and 8 bits (the WAC-like mosaic of
# world=synthetic: map=world_shaded). The detector for both Moons (detector=cnn_moon) was fine-tuned on its
# patches outside the held-out band (models/unetpp_moon_cpu/MODEL_CARD.md).
#   python -m trn.run +experiment=mc_5km world=synthetic detector=cnn_int8    (the Moon and detector before)
defaults:
  - synthetic
  - override /map: world_sensed
  - _self_

world:
  name: moonlike
  small_craters:
    min_diameter_km: 1.0
    n1_highland: 0.0794  # 10^-1.1
    shape: equilibrium
  roughness:
    amplitude_m: 30.0

# @package _global_
# A candidate for the next default world (issue 15): the synthetic Moon with its highlands nearer the real,
# saturated surface. Small craters from 1 km (not 2): the maria's N(>= 1 km) = 0.008 per km^2 keeps the
# production function's shape, the highlands' excess over it follows the equilibrium curve of Trask (1966),
# N(>= D) = 10^-1.1 D^-2 per km^2 (trn.world.scene.EQUILIBRIUM_K; trn.world.catalog.draw_craters), where the
# default world draws the steeper production function at N(>= 1 km) = 0.035 -- a fifth of equilibrium at
# 2 km, a seventh at 4 km. And a quarter of the 0.8-4 km fractal roughness, which at low suns looks like the
# degraded craters the catalog does not hold (experiments/eval_detector_sensed/README.md measures both).
# Not the default: no detector has trained on it, and the synthetic-Moon detector fails on it; how the
# detectors and the 5 km Monte Carlo do on it: experiments/eval_detector_sensed, experiments/mc_5km_sensed.
#   python -m trn.run +experiment=eval_detector_sensed world=moonlike task.publish=false
defaults:
  - synthetic
  - _self_

world:
  name: moonlike
  small_craters:
    min_diameter_km: 1.0
    n1_highland: 0.0794  # 10^-1.1
    shape: equilibrium
  roughness:
    amplitude_m: 30.0

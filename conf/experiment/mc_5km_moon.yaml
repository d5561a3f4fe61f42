# @package _global_
# mc_5km_sensed on the candidate world (world=moonlike: the highlands saturated to Trask's equilibrium from 1 km,
# a quarter of the roughness) with the detector for both Moons (detector=cnn_moon, models/unetpp_moon_cpu: the
# real-image network fine-tuned on this world's randomised patches outside the held-out band). 20 truths, as
# mc_5km_sensed; how the detector does on this band: experiments/eval_detector_moon.
#   python -m trn.run +experiment=mc_5km_moon
defaults:
  - mc_5km_sensed
  - override /world: moonlike
  - override /detector: cnn_moon
  - _self_

name: mc_5km_moon

task:
  publish_dir: ${paths.root_dir}/experiments/mc_5km_moon

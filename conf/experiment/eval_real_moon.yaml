# @package _global_
# eval_real for the detector for both Moons (detector=cnn_moon_pyramid, models/unetpp_moon_cpu), beside the
# network it was fine-tuned from (models/unetpp_real_cpu, as eval_real runs it), the Hough baseline and the
# synthetic-Moon detector, all in the same run on nac_dev with eval_real's rule.
#   python -m trn.run +experiment=eval_real_moon
defaults:
  - eval_real
  - override /detector: cnn_moon_pyramid
  - _self_

name: eval_real_moon

score:
  compare:
    single_scale: null  # eval_real's rows of the other network
    uncalibrated: null
    scenes_only: {detector: cnn_real_pyramid, scale: 1.0}
  publish_dir: ${paths.root_dir}/experiments/eval_real_moon

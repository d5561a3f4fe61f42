# @package _global_
# `python -m trn.run +experiment=eval_detector` (the shipped detector) or
# `... detector.checkpoint=PATH`, `detector=hough`, `detector=simulated detector.sigma_px=0.3`.
defaults:
  - override /task: eval_detector

name: eval_detector

task:
  publish_dir: ${paths.root_dir}/experiments/eval_detector

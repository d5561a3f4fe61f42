# @package _global_
# The real-image detector (models/unetpp_real_cpu) on the synthetic Moon's held-out band, scored exactly as
# eval_detector scores the synthetic-Moon detector: python -m trn.run +experiment=eval_detector_real
defaults:
  - override /task: eval_detector
  - override /detector: cnn_real_pyramid
  # still on the Moon before issue 15's default switch (2026-12-24), as its published numbers are: world=moonlike
  # reruns it on the default
  - override /world: synthetic

name: eval_detector_real

task:
  publish_dir: ${paths.root_dir}/experiments/eval_detector_real

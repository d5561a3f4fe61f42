# @package _global_
# train_detector_faint's control: the same fine-tune with the labels' relief floor (data.labels.min_relief, 0.2).
#   python -m trn.run +experiment=train_detector_faint_control
defaults:
  - train_detector_faint
  - _self_

name: train_detector_faint_control
task:
  patch_min_relief: null

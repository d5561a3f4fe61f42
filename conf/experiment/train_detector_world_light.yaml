# @package _global_
# train_detector_world, lighter: the real-image network (models/unetpp_real_cpu) fine-tuned at a lower rate on
# its scenes with fewer of the moonlike world's patches per epoch (600 of 1,900 beside 1,140 scenes, against
# all 1,900), so that it keeps more of what the scenes taught for real images (train_detector_world's epoch 0
# lost nac_dev F1: 0.633 -> 0.591) while it learns the world's saturated highlands and catalog centres.
# The same declared selection (nac_dev F1 at one scale, threshold 0.3); every epoch kept.
#   python -m trn.run +experiment=train_detector_world_light
defaults:
  - train_detector_world
  - _self_

name: train_detector_world_light
task:
  dataset_patches: 600
model:
  lr: 2.0e-4
trainer:
  max_epochs: 5

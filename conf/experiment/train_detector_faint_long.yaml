# @package _global_
# train_detector_faint, longer (session 34): every training patch outside the band's hold-out (1,900 of 2,000) and
# six epochs, after the four-epoch run gained 0.0025 F1 and found more craters at high precision (recall 0.686
# against 0.644 at ~0.91; models/unetpp_moon_cpu/MODEL_CARD.md, Tried and not shipped). The same declared rule:
# its last epoch on the seed-7 places under four suns must beat the shipped network's best mean F1 by >= 0.01
# with the centre std no more than 0.01 px worse.
#   python -m trn.run +experiment=train_detector_faint_long
defaults:
  - train_detector_faint
  - _self_

name: train_detector_faint_long
task:
  dataset_patches: null
trainer:
  max_epochs: 6
  max_time: "00:01:00:00"

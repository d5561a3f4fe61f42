# @package _global_
# The default detector (models/unetpp_moon_cpu) fine-tuned with the world's faint craters as targets (session 34).
# Why: eval_detector scores every catalog crater >= 10 px in the frame, but the world patches' targets start at
# relief 0.2 of a fresh crater's (data.labels.min_relief), and below 0.1 a crater is background the loss
# suppresses: on the band the craters of relief < 0.2 are found 0.08 of the time, those of 0.2-0.3 0.55
# (experiments/eval_detector/misses.csv). Here every crater from relief 0.05 is a target (0.025-0.05 ignored).
# Its control is train_detector_faint_control: the same recipe with the labels' floor, so the relief floor's
# effect is told from more fine-tuning. Declared before either was scored: each run's last epoch (the cosine's
# end) is scored on the seed-7 places outside the band under four suns at thresholds 0.3-0.55 (the selection
# command in models/unetpp_moon_cpu/MODEL_CARD.md); it replaces the shipped network only if its best mean F1
# over every catalog crater >= 10 px with its whole rim in the frame beats both the shipped network's and the
# control's by >= 0.01 with the centre std no more than 0.01 px worse.
#   python -m trn.run +experiment=train_detector_faint
defaults:
  - train_detector_nav
  - _self_

name: train_detector_faint
data:
  datasets:
    train: {n: 2000}
task:
  scene_bank: {n: 400}
  dataset_patches: 1200
  patch_min_relief: 0.05
model:
  lr: 2.0e-4
trainer:
  max_epochs: 4
  max_time: "00:01:00:00"

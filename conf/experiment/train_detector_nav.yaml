# @package _global_
# The navigation camera's detector (issue 15's synthetic-band targets): the detector for both Moons
# (models/unetpp_moon_cpu) fine-tuned further with the moonlike world's patches as most of each epoch -- 3,000
# places outside the held-out 150-180 E band (against 600 of 2,000), each under its own random sun and sensor
# (map=world_sensed_random, the training scenes' ranges), beside 400 domain-randomised scenes that keep some of
# the real-image variety. Selection is not on nac_dev: every epoch is kept and scored afterwards on 100 places
# outside the band that no training drew (data.datasets.train.seed=7). The rule, declared before the epochs were
# compared: by the F1 over every catalog crater >= 10 px with its whole rim in the frame (issue 15's band
# measure), (1) the epoch, each with the half turn at its best centre threshold in 0.3-0.55 (by 0.05; one run at
# 0.3 and eval_detector's task.thresholds sweep); (2) for it, the same without the half turn -- one pass when its
# best F1 is within 0.01 of the half turn's and its mean centre offsets within 0.15 px in x and y (the half turn
# doubles the network's cost); (3) for those, the smallest radius reported (detector.extraction.min_radius_px
# 2, 2.5, 3: most false alarms are peaks of craters under the catalog's 1.5 km), the smaller within 0.005. The
# band itself is scored once, by eval_detector, after the choice. (First
# declared with every epoch at cnn_moon's threshold 0.35; amended after epoch 0 alone was scored, which showed
# the fine-tune moved the heat's scale: at 0.35 its precision fell to 0.61, at 0.5 it was 0.89.)
#   python -m trn.run +experiment=train_detector_nav task.threads=2
# Tried in session 29 and not shipped (at most +0.011 F1 there, a worse centre): models/unetpp_moon_cpu's card,
# "Tried and not shipped".
defaults:
  - train_detector_world
  - _self_

name: train_detector_nav
data:
  datasets:
    train: {n: 3000}
task:
  scene_bank: {n: 400}
  init_from: ${paths.root_dir}/models/unetpp_moon_cpu/detector.ckpt
  select_on_images: null  # val_loss picks best.ckpt; the declared rule picks among the kept epochs
  threads: 2
model:
  lr: 3.0e-4
trainer:
  max_epochs: 6
  max_time: "00:01:15:00"

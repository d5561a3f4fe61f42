# @package _global_
# Train the real-image detector on domain-randomised synthetic scenes only (trn.detect.scenes): any sun,
# degradation continuum, sensor blur/noise/gamma. Model selection on labelled real images (scored, never
# trained on): task.select_on_images (default: ../shared's nac_dev; null to select on the scenes' val_loss).
#   python -m trn.run +experiment=train_detector_real
defaults:
  - /model: centernet_cpu
  - /trainer: cpu
  - override /task: train_detector

name: train_detector_real
task:
  data_source: scenes
  scene_bank: {n: 3000, seed: 0, size: 256, workers: 2, folder: null}
  val_fraction: 0.05
  num_workers: 1
  select_on_images: ${paths.root_dir}/../shared/data/real/nac_dev
  select_every_n_epochs: 1
  select_extraction: {center_threshold: 0.3}
trainer:
  max_epochs: 200
  max_time: "00:01:30:00"

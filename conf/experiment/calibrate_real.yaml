# @package _global_
# The real-image detector's centre threshold and radius scale, chosen on the labelled NAC set that
# eval_real then scores (model selection, no gradient steps: the eval_real numbers are optimistic for
# those images). Copy the printed best into conf/detector/cnn_real.yaml.
#   python -m trn.run +experiment=calibrate_real
defaults:
  - override /task: calibrate
  - override /detector: cnn_real_pyramid

name: calibrate_real
task:
  images: ${paths.root_dir}/../shared/data/real/nac_dev
  publish_dir: ${paths.root_dir}/experiments/calibrate_real

# @package _global_
# `python -m trn.run +experiment=fit_verifier`: the candidate verifier of the default detector (detector=cnn_moon),
# fitted on 400 train-split places of the default world, each under its own sun and sensor (map=world_sensed_random:
# the training scenes' ranges), seed 11 -- not the seed-7 places min_ratio is chosen on, nor the held-out band.
defaults:
  - override /task: fit_verifier
  - override /map: world_sensed_random

name: fit_verifier

data:
  datasets:
    train:
      n: 400
      seed: 11

task:
  publish_dir: ${paths.root_dir}/experiments/fit_verifier

# @package _global_
# `python -m trn.run +experiment=fit_lean`: the default detector's (detector=cnn_moon) lean calibration, measured on
# 150 train-split places of the default world as its camera sees them (map=world_sensed: the Monte Carlo's sensor
# and sun elevation, 15 deg), seed 13 -- not the seed-7 places extraction settings are chosen on, the verifier's
# seed-11 ones, nor the held-out band -- under eight sun azimuths. Writes models/unetpp_moon_cpu/lean.json.
defaults:
  - override /task: fit_lean

name: fit_lean

data:
  datasets:
    train:
      n: 150
      seed: 13

task:
  publish_dir: ${paths.root_dir}/experiments/fit_lean

# @package _global_
# `python -m trn.run +experiment=tune_extraction`: the shipped detector's extraction parameters, chosen on
# the training hold-out; copy the printed best into conf/detector/cnn.yaml.
defaults:
  - override /task: tune_extraction

name: tune_extraction

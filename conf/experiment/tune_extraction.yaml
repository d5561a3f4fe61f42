# @package _global_
# `python -m trn.run +experiment=tune_extraction`: the shipped detector's extraction parameters, chosen on
# the training hold-out; copy the printed best into conf/detector/cnn.yaml.
defaults:
  - override /task: tune_extraction
  # still on the Moon before issue 15's default switch (2026-12-24), as its published numbers are: world=moonlike
  # (with detector=cnn_moon) reruns it on the default
  - override /world: synthetic
  - override /detector: cnn

name: tune_extraction

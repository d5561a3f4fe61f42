# @package _global_
# Train the crater detector: `python -m trn.run +experiment=train_detector` (CPU default);
# the paper's: `... model=unetpp_r50_paper trainer=gpu`.
defaults:
  - /model: unetpp_cpu
  - /trainer: cpu
  - override /task: train_detector

name: train_detector

# @package _global_
# Train the crater detector: `python -m trn.run +experiment=train_detector` (CPU default);
# the paper's: `... model=unetpp_r50_paper trainer=gpu`.
defaults:
  - /model: unetpp_cpu
  - /trainer: cpu
  - override /task: train_detector
  # still on the Moon before issue 15's default switch (2026-12-24), as its published numbers are: world=moonlike
  # reruns it on the default
  - override /world: synthetic

name: train_detector

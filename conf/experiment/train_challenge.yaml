# @package _global_
# Train the challenge variant on 512x512 renders of the same 100 km patches (195 m/px), stopping early
# after 15 epochs without improvement. On a GPU with mixed precision (the variant's set-up):
#   python -m trn.run +experiment=train_challenge trainer=gpu model.encoder_weights=imagenet
# (trainer=gpu is 16-mixed; ImageNet weights must be in the local caches). The default runs anywhere.
defaults:
  - /model: challenge
  - /trainer: cpu
  - override /task: train_detector
  # still on the Moon before issue 15's default switch (2026-12-24), as its published numbers are: world=moonlike
  # reruns it on the default
  - override /world: synthetic

name: train_challenge

camera:
  width: 512
  height: 512

task:
  early_stopping_patience: 15

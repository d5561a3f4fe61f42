# @package _global_
# Train the challenge variant on 512x512 renders of the same 100 km patches (195 m/px), on a GPU with
# mixed precision, stopping early after 15 epochs without improvement:
#   python -m trn.run +experiment=train_challenge            (CPU: ... trainer=cpu model.encoder_weights=null)
defaults:
  - /model: challenge
  - /trainer: gpu
  - override /task: train_detector

name: train_challenge

camera:
  width: 512
  height: 512

task:
  early_stopping_patience: 15

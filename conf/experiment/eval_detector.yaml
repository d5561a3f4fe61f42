# @package _global_
# `python -m trn.run +experiment=eval_detector task.checkpoint=PATH`
defaults:
  - override /task: eval_detector

name: eval_detector

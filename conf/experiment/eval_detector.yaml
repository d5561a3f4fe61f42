# @package _global_
# `python -m trn.run +experiment=eval_detector` (the shipped detector) or
# `... detector.checkpoint=PATH`, `detector=hough`, `detector=simulated detector.sigma_px=0.3`.
# Since 2026-12-24 on the default world (world=moonlike, map=world_sensed) with the detector for both Moons
# (detector=cnn_moon), beside the synthetic-Moon detector that was the default until then (cnn).
defaults:
  - /detector@task.also.cnn: cnn
  # a candidate, not the default: the shipped detector with its verifier (conf/detector/cnn_moon_verified.yaml)
  - /detector@task.also.cnn_moon_verified: cnn_moon_verified
  - override /task: eval_detector

name: eval_detector

task:
  publish_dir: ${paths.root_dir}/experiments/eval_detector
  # the recall-precision trade along the centre threshold, from the same run (detector=cnn_moon runs at 0.35)
  thresholds: [0.35, 0.4, 0.45, 0.5]

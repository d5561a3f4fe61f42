# @package _global_
# The held-out band of the world as a camera would see it (map=world_sensed: the DEM shaded for a sun at 120 deg
# azimuth, 15 deg elevation, soft shadows, a sensor's blur, noise, offset and gamma), scored as eval_detector
# scores: the real-image detector as mc_5km_sensed runs it (detector=cnn_real, one scale), beside it the same
# network as a two-level pyramid (cnn_real_nav), the synthetic-Moon detector (cnn) and the Hough baseline.
#   python -m trn.run +experiment=eval_detector_sensed
defaults:
  - /detector@task.also.cnn_real_nav: cnn_real_nav
  - /detector@task.also.cnn: cnn
  - override /task: eval_detector
  # still on the Moon before issue 15's default switch (2026-12-24), as its published numbers are: world=moonlike
  # reruns it on the default
  - override /world: synthetic
  - override /map: world_sensed
  - override /detector: cnn_real
  - _self_

name: eval_detector_sensed

task:
  publish_dir: ${paths.root_dir}/experiments/eval_detector_sensed

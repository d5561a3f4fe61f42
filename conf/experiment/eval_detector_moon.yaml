# @package _global_
# eval_detector on the candidate world (world=moonlike) as a camera sees it (map=world_sensed: sun 120 deg
# azimuth, 15 deg elevation, the sensor model): the detector for both Moons (detector=cnn_moon,
# models/unetpp_moon_cpu, fine-tuned on this world's randomised patches outside the held-out band) beside the
# network it started from (cnn_real), the synthetic-Moon detector (cnn) and the Hough baseline, on the same images.
#   python -m trn.run +experiment=eval_detector_moon
defaults:
  - /detector@task.also.cnn_real: cnn_real
  - /detector@task.also.cnn: cnn
  - override /task: eval_detector
  - override /world: moonlike
  - override /map: world_sensed
  - override /detector: cnn_moon
  - _self_

name: eval_detector_moon

task:
  publish_dir: ${paths.root_dir}/experiments/eval_detector_moon

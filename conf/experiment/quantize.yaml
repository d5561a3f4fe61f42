# @package _global_
# The shipped detector's int8 network (models/unetpp_cpu/detector_int8.pt, used by mc_5km's
# detector.precision=int8), calibrated on training places and checked against the float network on
# held-out ones; published to experiments/quantize.
#   python -m trn.run +experiment=quantize      (make quantize)
defaults:
  - override /task: quantize
  # still on the Moon before issue 15's default switch (2026-12-24), as its published numbers are: world=moonlike
  # (with detector=cnn_moon) reruns it on the default
  - override /world: synthetic
  - override /detector: cnn

name: quantize
task:
  publish_dir: ${paths.root_dir}/experiments/quantize

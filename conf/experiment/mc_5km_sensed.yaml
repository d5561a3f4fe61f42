# @package _global_
# mc_5km on the world as a camera would see it (map=world_sensed: the DEM shaded for a sun at 120 deg
# azimuth, 15 deg elevation, soft shadows, a sensor's blur, noise, offset and gamma) with the real-image
# detector (models/unetpp_real_cpu, trained on domain-randomised scenes only, at one scale: detector=cnn_real)
# -- the navigation chain with a detector that works on real images (issue 15), on images it was not drawn
# from. 20 truths, not 50 (trial i flies truth i mod 20): this detector and rendering run at ~8 frames/s on
# 2 cores, against the int8 synthetic-Moon detector's ~50 on the WAC-like mosaic.
#   python -m trn.run +experiment=mc_5km_sensed
#   python -m trn.run +experiment=mc_5km_sensed detector=cnn_int8   (the synthetic-Moon detector on these images)
defaults:
  - mc_5km
  # still on the Moon before issue 15's default switch (2026-12-24), as its published numbers are: world=moonlike
  # reruns it on the default
  - override /world: synthetic
  - override /map: world_sensed
  - override /detector: cnn_real
  - _self_

name: mc_5km_sensed

task:
  realizations: 20
  publish_dir: ${paths.root_dir}/experiments/mc_5km_sensed

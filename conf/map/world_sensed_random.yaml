# map=world_sensed with domain randomisation, for training on the world's patches: each frame under its own sun
# (any azimuth, elevation 5-55 deg with low suns favoured, shadow fill 0.01-0.12) and its own random sensor (blur,
# shot and read noise, offset, gamma: trn.world.sensor.random_sensor), drawn from the frame's seed -- the ranges
# the training scenes draw from (trn.detect.scenes). Narrow them with e.g. map.randomize.sun_elevation_deg=[10,30].
defaults:
  - world_sensed
  - _self_

randomize: {}

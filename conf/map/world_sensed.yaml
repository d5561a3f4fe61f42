# The world as a camera would see it, not as the WAC-like mosaic draws it: the DEM and albedo shaded per patch
# for a sun that is not due east (dem+sun, soft-edged shadows lit by scattered light, as the real-image
# detector's training scenes are shaded), then exposed by a sensor model (trn.world.sensor: blur, shot and read
# noise, offset, gamma, 8 bits; each frame's noise its own, seeded by the camera position). Sweep the sun with
#   map.source.sun_azimuth_deg=60 map.source.sun_elevation_deg=10
_target_: trn.world.sensor.SensorMap
source:
  _target_: trn.world.world_dem_sun
  world: ${world}
  sun_azimuth_deg: 120.0  # east-south-east: off the image axes, as the real sun is away from the equator
  sun_elevation_deg: 15.0
  lunar_lambert_L: 0.7
  margin_px: 64
  fill: 0.05
  penumbra_px: 0.6
sensor:  # LROC-like middle of the training scenes' ranges (trn.world.sensor.random_sensor)
  psf_sigma_px: 0.7
  full_well_e: 20000.0
  fill_fraction: 0.7
  read_noise_e: 20.0
  offset: 0.02
  gamma: 0.8
seed: 0

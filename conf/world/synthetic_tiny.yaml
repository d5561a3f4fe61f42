# @package _global_
# A coarse synthetic Moon for tests and smoke runs: 8 px/deg, craters from 8 km, 30 deg tiles;
# a tile builds in about a second.
defaults:
  - synthetic
  - _self_

world:
  name: synthetic_tiny
  pixels_per_degree: 8
  tile_deg: 30
  small_craters:
    min_diameter_km: 8.0

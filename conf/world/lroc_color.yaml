# @package _global_
# The shipped LROC colour mosaic (2.67 km/px albedo) with the real LROC + Head catalogs: no synthetic
# terrain, a quick real-data path.
defaults:
  - override /map: lroc_color
  - override /catalog: lroc_head

world:
  name: lroc_color

# @package _global_
# Build the default world (all tiles) and the figure in experiments/world/: `make world`.
defaults:
  - override /task: build_world

name: build_world

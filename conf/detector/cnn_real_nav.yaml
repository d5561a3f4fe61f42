# The real-image detector as a navigation camera runs it: cnn_real_pyramid's two levels (each tile also run
# enlarged 2x for the craters under 10 px radius, most of a descent's fixes) without test-time flips (4x the
# frames/s), and radii as the network draws them (rim crest, as the world's catalog lists them: no box
# convention scale).
defaults:
  - cnn_real_pyramid
  - _self_

radius_scale: 1.0
detector:
  tta: none

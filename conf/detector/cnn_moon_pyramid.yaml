# The detector for both Moons (models/unetpp_moon_cpu: the real-image network fine-tuned on the moonlike world's
# randomised patches beside its scenes) as the real-image scoring runs it: cnn_real_pyramid's two levels and
# test-time flips; centre threshold (and radius scale, the same 1.4) chosen for this network by
# `+experiment=calibrate_real detector=cnn_moon_pyramid` on nac_dev (model selection on the scored images;
# session 27's network: 0.35 / 1.4, F1 0.603 on the grid, held-out check 0.600).
defaults:
  - cnn_real_pyramid
  - _self_

detector:
  checkpoint: ${paths.root_dir}/models/unetpp_moon_cpu/detector.ckpt
  center_threshold: 0.35

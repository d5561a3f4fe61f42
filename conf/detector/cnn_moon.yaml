# The detector for both Moons (models/unetpp_moon_cpu: the real-image network fine-tuned on the moonlike world's
# randomised patches beside its scenes) at one scale, as a navigation camera runs it. Its centre threshold was
# chosen on 100 places outside the held-out band that no training drew (the recall-precision knee:
# models/unetpp_moon_cpu/MODEL_CARD.md), higher than cnn_real's, which was chosen for nac_dev's boxes.
# Each frame is also run half-turned (tta: rot180, 2x the network's work) and the maps averaged: the fine-tuned
# network has a centre offset of its own (-0.2 px in x on the band, which turns with the image: it flips sign
# when the image is mirrored), and a half turn cancels a constant offset in x and y alike (the model card).
defaults:
  - cnn_real
  - _self_

checkpoint: ${paths.root_dir}/models/unetpp_moon_cpu/detector.ckpt
center_threshold: 0.4
tta: rot180

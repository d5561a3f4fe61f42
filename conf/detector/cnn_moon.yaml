# The detector for both Moons (models/unetpp_moon_cpu: the real-image network fine-tuned on the moonlike world's
# randomised patches beside its scenes) at one scale, as a navigation camera runs it. Its centre threshold was
# chosen on 100 places outside the held-out band that no training drew (the recall-precision knee:
# models/unetpp_moon_cpu/MODEL_CARD.md), higher than cnn_real's, which was chosen for nac_dev's boxes.
defaults:
  - cnn_real
  - _self_

checkpoint: ${paths.root_dir}/models/unetpp_moon_cpu/detector.ckpt
center_threshold: 0.4

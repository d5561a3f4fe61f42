# The default detector since 2026-12-24: the detector for both Moons (models/unetpp_moon_cpu: the real-image network fine-tuned on the moonlike world's
# randomised patches beside its scenes) at one scale, as a navigation camera runs it. Its centre threshold was
# chosen on 100 places outside the held-out band that no training drew (the recall-precision knee:
# models/unetpp_moon_cpu/MODEL_CARD.md), higher than cnn_real's, which was chosen for nac_dev's boxes.
# Each frame is also run half-turned (tta: rot180, 2x the network's work) and the maps averaged: the fine-tuned
# network has a centre offset of its own frame, and a half turn cancels such an offset in x and y alike (one
# from the shading it would not: the turned image's sun is turned too). On the band: x bias -0.35 -> -0.08 px
# (session 26's network; experiments/eval_detector_moon).
defaults:
  - cnn_real
  - _self_

checkpoint: ${paths.root_dir}/models/unetpp_moon_cpu/detector.ckpt
center_threshold: 0.35
tta: rot180
# Since session 35 the network runs on a bfloat16 copy of its weights (the CPU's bf16 units), and the rim-circle
# search's first grid is no finer than 1 px (rim_grid_px, trn.detect.peaks.circle_fit_on_rim: fewer circles for
# the 8-15 px peaks, the same search from 15 px), for issue 15's 20 img/s (`make bench` times it beside the
# float32 detector as published until session 34: detector.precision=fp32 detector.extraction.rim_grid_px=null).
# The rule, set before scoring: on the seed-7 places under four suns (the selection command in
# models/unetpp_moon_cpu/MODEL_CARD.md; `python -m trn.eval.selection`) mean F1 at 0.35 no more than 0.003 below
# float32's, radial std no more than 0.005 px above it. bf16 + 1 px: F1 0.8044 against 0.8064, std 0.3548 against
# 0.3586 px. A first grid twice as coarse at every radius (tried first) passed that rule (0.8038, 0.3598) but lost
# the largest craters -- recall >= 80 px across 0.317 -> 0.258 on those places, 0.48 -> 0.43 on the band, where
# it was seen first -- so the rule now reads the recall by size too (bf16 + 1 px: 0.317).
precision: bf16
extraction:
  rim_grid_px: 1.0
  # Since session 31 the rim-circle refinement starts at 8 px of radius, not cnn_real's 10: the 8-10 px peaks
  # were this detector's worst-centred (radial error 0.80 px mean, 0.49 std on 100 places outside the band).
  # Chosen on those places under four suns before the band was scored (rim_refine_min_px 7 / 8 / 10: radial
  # std 0.3650 / 0.3641 / 0.3691 px, F1 0.8069 / 0.8064 / 0.8053; models/unetpp_moon_cpu/MODEL_CARD.md).
  rim_refine_min_px: 8.0
# Its centre lean by crater size and sun, measured on 150 places outside the band under eight suns
# (`+experiment=fit_lean`, experiments/fit_lean): the Monte Carlo subtracts it at its map's sun from the
# detections the filter is given. The detections themselves (eval_detector, characterize_6500) are the raw ones.
lean: ${paths.root_dir}/models/unetpp_moon_cpu/lean.json

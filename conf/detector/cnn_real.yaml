# The real-image U-Net++ (centernet head, trained on domain-randomised scenes): models/unetpp_real_cpu.
_target_: trn.detect.detectors.CnnDetector
checkpoint: ${paths.root_dir}/models/unetpp_real_cpu/detector.ckpt
center_threshold: 0.25  # heatmap peak threshold, chosen on nac_dev (see the model card: a selection on the scored images)
batch_size: 4  # images a forward pass: on 2 CPU cores 1.05-1.6x the images/s of 16 (sessions 30-31: make bench, a scratch run)
precision: fp32  # or bf16: a bfloat16 copy of the network's weights (the CPU's bf16 units; cnn_moon's forward pass 1.44x,
# end to end 1.07-1.11x on 2 cores, F1 -0.002 on the seed-7 places: models/unetpp_moon_cpu/MODEL_CARD.md). No int8 copy
tta: none  # test-time augmentation (trn.detect.model.TTA_VIEWS): none | rot180 (2x) | hflip (2x) | flips (4x) | dihedral (8x)
extraction:  # the rest of trn.detect.peaks.extract_peaks
  min_radius_px: 2.0
  nms_radius_frac: 0.6
  drop_border: false
  # Peaks of radius >= 10 px moved toward the circle along which the rim probabilities are highest
  # (trn.detect.peaks.circle_on_rim): a large crater's broad heat peak is its worst centre. The circle's
  # centre weighs r^2 / (r^2 + 12^2) against the peak's (half at 12 px, 0.92 at 40 px). Chosen on the
  # world's train-split images, not the scored band; it costs a ~0.2 px sunward bias
  # (experiments/eval_detector_real/README.md)
  rim_refine: circle
  rim_refine_min_px: 10.0
  rim_blend_px: 12.0
# The file of its measured centre lean by crater size and sun (trn.eval.lean, `+experiment=fit_lean`), which the
# Monte Carlo subtracts at its map's sun from the detections the filter is given; null: none
lean: null

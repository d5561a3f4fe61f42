# The real-image U-Net++ (centernet head, trained on domain-randomised scenes): models/unetpp_real_cpu.
_target_: trn.detect.detectors.CnnDetector
checkpoint: ${paths.root_dir}/models/unetpp_real_cpu/detector.ckpt
center_threshold: 0.25  # heatmap peak threshold, chosen on nac_dev (see the model card: a selection on the scored images)
batch_size: 16
extraction:  # the rest of trn.detect.peaks.extract_peaks
  min_radius_px: 2.0
  nms_radius_frac: 0.6
  drop_border: false
  # Peaks of radius >= 20 px moved to the circle along which the rim probabilities are highest
  # (trn.detect.peaks.circle_on_rim): a large crater's broad heat peak is its worst centre. 20 px, not
  # 10: from 10 px it pulled centres ~0.25 px sunward (chosen on the world's train-split images, not
  # the scored band: experiments/eval_detector_real/README.md)
  rim_refine: circle
  rim_refine_min_px: 20.0

# The real-image detector (detector=cnn_real) as a two-level image pyramid: each tile also run enlarged 2x,
# which reports the craters under 10 px radius (trn.detect.detectors.MultiScaleDetector), with test-time
# augmentation (the mean heatmap of the four mirror images). center_threshold and radius_scale were chosen
# by `+experiment=calibrate_real` on the labelled NAC set (experiments/calibrate_real): the scale
# turns the network's rim-crest radius into the labels' box convention.
_target_: trn.detect.detectors.MultiScaleDetector
zoom: 2.0
split_radius_px: 10.0  # in the network's radii (before radius_scale)
radius_scale: 1.4
detector:
  _target_: trn.detect.detectors.CnnDetector
  checkpoint: ${paths.root_dir}/models/unetpp_real_cpu/detector.ckpt
  center_threshold: 0.4
  tta: flips
  batch_size: 4  # as detector=cnn_real (1.05-1.6x the images/s of 16 on 2 cores)
  extraction:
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

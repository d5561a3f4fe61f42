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
  batch_size: 16
  extraction:
    min_radius_px: 2.0
    nms_radius_frac: 0.6
    drop_border: false

# The trained U-Net++ (the shipped checkpoint by default).
_target_: trn.detect.detectors.CnnDetector
checkpoint: ${paths.root_dir}/models/unetpp_cpu/detector.ckpt
rim_threshold: 0.5
center_threshold: 0.5
batch_size: 8
extraction:  # trn.detect.extract.extract_craters; chosen on the training hold-out (+experiment=tune_extraction)
  min_center_px: 2
  drop_border: true  # a center cut by the frame edge has a biased centroid
  rim_only_min_px: 8.0  # closed rim rings this large (semi-axis, px) count without a center detection; null: off
  ring_residual_px: 1.75
  ring_coverage: 0.85
  ring_score: 0.6
  ring_axis_ratio: 0.8

# The synthetic-Moon U-Net++ (models/unetpp_cpu): the default detector until 2026-12-24, trained on world=synthetic's
# WAC-like mosaic (sun due east); on real images and the default world it fails (models/unetpp_moon_cpu/MODEL_CARD.md).
_target_: trn.detect.detectors.CnnDetector
checkpoint: ${paths.root_dir}/models/unetpp_cpu/detector.ckpt
rim_threshold: 0.5
center_threshold: 0.7  # this and extraction: chosen by +experiment=tune_extraction on the training hold-out
batch_size: 8
precision: fp32  # or int8: its int8 network beside the checkpoint (task=quantize writes it), ~1.8x faster on a CPU
extraction:  # the rest of trn.detect.extract.extract_craters
  min_center_px: 4
  drop_border: true  # a center cut by the frame edge has a biased centroid
  rim_only_min_px: 8.0  # rim-map circles this large (radius, px) count without a center detection; null: off
  rim_only_max_px: null  # null: half the frame
  ring_support: 0.75  # of the circle's length on the rim map
  ring_hough_param2: 0.5  # cv2.HOUGH_GRADIENT_ALT's circle 'perfectness'
  ring_axis_ratio: 0.8

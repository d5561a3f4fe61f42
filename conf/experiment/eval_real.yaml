# @package _global_
# The detector on real LRO NAC images it never trained on (../shared/data/real/nac_dev: 8 images, 8,412
# labelled craters; GPL-3.0, read in place, never copied or trained on), with the Hough baseline and the
# previous (synthetic-only, 2026-12-14) detector in the same run. Point score.images at your own labelled set.
#   python -m trn.run +experiment=eval_real
defaults:
  - override /task: score
  - override /detector: cnn_real_pyramid  # the shipped real-image network, as a two-level pyramid

name: eval_real

score:
  images: ${paths.root_dir}/../shared/data/real/nac_dev
  compare:  # in the same run, scored alike (names of conf/detector options, or detector configs)
    single_scale: {detector: cnn_real, scale: 1.0}  # the same network without the enlarged pass
    uncalibrated:  # the pyramid as published before calibrate_real: threshold 0.25, radii as the network's, no TTA
      scale: 1.0
      detector:
        _target_: trn.detect.detectors.MultiScaleDetector
        zoom: 2.0
        split_radius_px: 10.0
        detector:
          _target_: trn.detect.detectors.CnnDetector
          checkpoint: ${paths.root_dir}/models/unetpp_real_cpu/detector.ckpt
          center_threshold: 0.25
          batch_size: 16
          extraction: {min_radius_px: 2.0, nms_radius_frac: 0.6, drop_border: false}
    hough: {detector: hough_alt, scale: 1.0}
    previous: {detector: cnn_synthetic, scale: 1.0}
  references:  # printed beside the results (keys are MLflow-safe names)
    previous_detector_issue15: "F1 0.079 (P 0.204, R 0.049), models/unetpp_cpu, same rule"
    pycda_0_1_16_tiny: "F1 ~0.29 (../shared/data/real/README.md)"
  publish_dir: ${paths.root_dir}/experiments/eval_real

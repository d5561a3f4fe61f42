# OpenCV Hough circles: the classical baseline.
_target_: trn.detect.detectors.HoughDetector
min_radius: 3
max_radius: 60
param1: 120.0
param2: 20.0
min_dist: 6.0

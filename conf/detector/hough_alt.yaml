# OpenCV Hough circles with the settings of the real-image reference point (../shared/data/real/README.md):
# median blur 5, HOUGH_GRADIENT_ALT, dp 1.5, param1 200, param2 0.5, radius 6-60 px. min_dist is not given
# there; 10 px is used here.
_target_: trn.detect.detectors.HoughDetector
method: alt
blur: median
dp: 1.5
param1: 200.0
param2: 0.5
min_radius: 6
max_radius: 60
min_dist: 10.0

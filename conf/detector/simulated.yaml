# Catalog projections + Gaussian noise (the paper's characterised sigma by default), misses, false alarms.
_target_: trn.detect.detectors.SimulatedDetector
sigma_px: 0.4285
miss_rate: 0.0
false_alarm_rate: 0.0
min_diameter_px: 0.0
seed: 0

# Truth projections + N(0, sigma) per axis, misses and false alarms; faults for robustness studies.
_target_: trn.sim.sources.SimulatedSource
sigma_px: 0.4285          # the paper's characterised sigma
miss_rate: 0.0
false_alarm_rate: 0.0     # false alarms per true crater in view
min_diameter_px: 10.0     # smallest crater the detector reports
bias_px: [0.0, 0.0]
dropouts: []              # runs of frames without detections: [[start, length], ...]
wrong_match_rate: 0.0     # fraction of detections moved 6-20 px (planted wrong associations)
width: ${camera.width}
height: ${camera.height}

# The navigation Monte Carlo (its settings as in task=monte_carlo) once per fault case; each case's values
# are merged into `measurement` (the simulated detector).
defaults:
  - monte_carlo
  - _self_

_target_: trn.tasks.fault_matrix.run
n_trials: 20
diverged_factor: 3.0   # a case is bounded if its final 3D error is within this factor of the baseline's
cases:
  baseline: {}
  false_alarms_25: {false_alarm_rate: 0.25}
  false_alarms_50: {false_alarm_rate: 0.5}
  misses_25: {miss_rate: 0.25}
  misses_50: {miss_rate: 0.5}
  blackout_20_frames: {dropouts: [[100, 20], [300, 20]]}
  bias_2px: {bias_px: [2.0, 0.0]}
  wrong_matches_10: {wrong_match_rate: 0.1}
  wrong_matches_25: {wrong_match_rate: 0.25}

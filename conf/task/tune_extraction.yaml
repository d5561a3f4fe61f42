# Choose the CNN's extraction parameters on the training set's validation hold-out (never the test set).
_target_: trn.tasks.tune_extraction.run
_partial_: true
split: train
val_fraction: 0.1  # as task=train_detector's hold-out
seed: 0
tau_px: 2.0
min_diameter_px: 10.0
min_relief: ${data.labels.min_relief}
in_frame: true
grid:  # detector.<threshold> or detector.extraction.<key>: values to try (all combinations)
  center_threshold: [0.5, 0.7]
  min_center_px: [2, 4]
  ring_support: [0.65, 0.75, 0.85]
  rim_only_min_px: [8.0, null]

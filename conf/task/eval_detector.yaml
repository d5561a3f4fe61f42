# Score `detector` (and the Hough baseline beside it) on the held-out `test` dataset.
_target_: trn.tasks.eval_detector.run
_partial_: true
split: test
tau_px: 2.0
min_diameter_px: 10.0
baseline: true

# Score a detector checkpoint (and the Hough baseline) on the held-out `test` dataset.
_target_: trn.tasks.eval_detector.run
_partial_: true
checkpoint: ${paths.root_dir}/models/unetpp_cpu/detector.ckpt  # the shipped detector; or a run's checkpoints/best.ckpt
split: test
tau_px: 2.0
min_diameter_px: 10.0
rim_threshold: 0.5
center_threshold: 0.5
baseline: true

# Choose a CNN detector's centre threshold and radius scale on labelled images (trn.tasks.calibrate).
_target_: trn.tasks.calibrate.run
_partial_: true
images: null  # a folder of images, each with a label file of the same stem (.txt/.csv/.tsv)
center_thresholds: [0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5, 0.6]
radius_scales: [1.0, 1.1, 1.2, 1.25, 1.3, 1.35, 1.4, 1.5]
r_min: 6.0  # the scoring rule, as task=score's defaults
r_max: 60.0
center_frac: 0.5
radius_frac: 0.5
bins: [6, 10, 20, 60]
tile: 256
overlap: 128
merge_px: 3.0
folds: 2  # the held-out check: images in this many groups, each scored at the point best on the others (0: none)
publish_dir: null
publish: null  # null: only the experiment's canonical run publishes | true | false

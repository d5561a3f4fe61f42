# Score `detector` (and the Hough baseline beside it) on the held-out `test` dataset.
defaults:
  - /detector@baseline: hough  # the baseline scored beside `detector`: conf/detector/hough.yaml (null: none)
  - _self_

_target_: trn.tasks.eval_detector.run
_partial_: true
split: test
tau_px: 2.0
min_diameter_px: 10.0
# The headline score counts the craters an image can show: whole rim in the frame (the challenge's "fully
# observable" rule) and relief >= min_relief of a fresh crater's (as the labels). null / false: all.
min_relief: ${data.labels.min_relief}
in_frame: true
publish_dir: null  # also write scores.csv, recall_by_size.csv and the figures here
# Other detectors scored beside `detector` on the same images, by name (their metrics: NAME_recall, ...): in an
# experiment's defaults, `- /detector@task.also.NAME: cnn` (conf/experiment/eval_detector_sensed.yaml).
also: {}
# Also score `detector` at these centre thresholds (e.g. [0.3,0.4,0.5]), from its one run: its detections with a
# peak score >= t (what a one-scale CNN run at t finds; trn.tasks.eval_detector.threshold_sweep). Run the
# detector at or below the lowest. null: none.
thresholds: null
publish: null      # null: only the experiment's canonical run publishes (trn/workflow/publish.py) | true | false

# @package _global_
# Compare a sweep's child runs: python -m trn.run task=compare parent=<parent run id> (default: the latest sweep)
task:
  _target_: trn.tasks.compare.run
  _partial_: true
  parent: ${parent}
  metrics: ${compare.metrics}
  tracking_uri: null   # null: this project's store (logger.tracking_uri)
  output: null         # CSV path; null: compare.csv in the run folder

parent: latest
compare:
  # The metrics printed beside the varying overrides, those the children have (`compare.metrics=[a,b]`;
  # null: every metric all children have). The CSV always holds every metric all children have.
  metrics: [final_pos_mean_m, steady_pos_mean_m, steady_vel_mean_mps, pcrb_steady_pos_m, converged_fraction,
            nees_in_band_fraction, matches_per_frame]

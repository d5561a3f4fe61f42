# @package _global_
# Compare a sweep's child runs: python -m trn.run task=compare parent=<parent run id> (default: the latest sweep)
task:
  _target_: trn.tasks.compare.run
  _partial_: true
  parent: ${parent}
  metrics: null        # e.g. [final_pos_mean_m,steady_pos_mean_m]; null: every metric all children have
  tracking_uri: null   # null: this project's store (logger.tracking_uri)
  output: null         # CSV path; null: compare.csv in the run folder

parent: latest

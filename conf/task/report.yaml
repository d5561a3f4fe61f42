# Rewrite experiments/<name>/README.md from the MLflow store (the newest published run of each).
_target_: trn.tasks.report.run
_partial_: true
tracking_uri: null      # null: this project's store
experiments_dir: null   # null: the repo's experiments/

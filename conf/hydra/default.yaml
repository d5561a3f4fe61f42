# Run and sweep folders under the repo's outputs/. The `trn.uid` stamp keeps two jobs that start
# in the same second apart; a sweep's jobs share one sweep folder, one subfolder each.
run:
  dir: ${paths.output_dir}/runs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${trn.uid:}_${name}
sweep:
  dir: ${paths.output_dir}/multiruns/${now:%Y-%m-%d}/${now:%H-%M-%S}_${trn.uid:}_${name}
  subdir: ${hydra.job.num}
job:
  chdir: false
callbacks:
  # One MLflow parent run per multirun; each job nests its own run under it.
  mlflow_sweep:
    _target_: trn.tracking.callback.MlflowSweepCallback

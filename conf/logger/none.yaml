# No tracking: metrics are printed and returned, nothing is written to MLflow.
_target_: trn.tracking.NoTracking

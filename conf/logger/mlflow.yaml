# One MLflow run per job in a local SQLite store; `make ui` shows it. MLFLOW_TRACKING_URI in the
# environment (e.g. a team server) wins over tracking_uri.
_target_: trn.tracking.MlflowTracking
tracking_uri: sqlite:///${paths.output_dir}/mlflow.db
experiment_name: ${name}
# Where new experiments keep their artifacts when the store is local.
artifact_location: ${paths.output_dir}/mlartifacts

"""The researcher's workflow on top of the MLflow store: compare a sweep's runs, write the experiment reports."""

"""Experiment tracking: one MLflow run per Hydra job, nested under a parent run for a multirun.

``logger=mlflow`` (default) builds :class:`MlflowTracking`; ``logger=none`` builds :class:`NoTracking`.
Both give a task a tracker with the same methods, so tasks never check which one they got.
"""

from trn.tracking.base import NullTracker, Tracker, Tracking
from trn.tracking.mlflow_tracking import MlflowTracking, NoTracking

__all__ = ["MlflowTracking", "NoTracking", "NullTracker", "Tracker", "Tracking"]

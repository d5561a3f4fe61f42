"""Evaluation: detection metrics against the catalog (``metrics``)."""

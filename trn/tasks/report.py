"""``make report`` (``python -m trn.run task=report``): rewrite experiments/<name>/README.md from the store."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from trn.tracking import store
from trn.workflow.report import write_reports


def run(cfg: DictConfig, tracker, tracking_uri: str | None = None, experiments_dir: str | None = None) -> dict:
    uri = store.resolve_uri(tracking_uri or f"sqlite:///{cfg.paths.output_dir}/mlflow.db")
    folder = Path(experiments_dir or Path(cfg.paths.root_dir) / "experiments")
    written = write_reports(store.client_for(uri), folder)
    for path in written:
        print(f"wrote {path}")
    return {"reports": float(len(written))}

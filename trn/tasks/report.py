"""``make report`` (``python -m trn.run task=report``): rewrite experiments/<name>/README.md from the store."""

from __future__ import annotations

from pathlib import Path

from omegaconf import DictConfig

from trn.tracking import store
from trn.workflow.report import fill_generated_sections, write_reports

#: hand-written documents with generated sections (<!-- trn-report: NAME --> ... <!-- /trn-report -->)
DOCUMENTS = [
    "README.md",
    "models/unetpp_real_cpu/MODEL_CARD.md",
    "models/unetpp_cpu/MODEL_CARD.md",
    "models/unetpp_moon_cpu/MODEL_CARD.md",
]


def run(cfg: DictConfig, tracker, tracking_uri: str | None = None, experiments_dir: str | None = None) -> dict:
    uri = store.resolve_uri(tracking_uri or f"sqlite:///{cfg.paths.output_dir}/mlflow.db")
    folder = Path(experiments_dir or Path(cfg.paths.root_dir) / "experiments")
    written = write_reports(store.client_for(uri), folder)
    client = store.client_for(uri)
    for doc in DOCUMENTS:
        path = Path(cfg.paths.root_dir) / doc
        if path.is_file() and fill_generated_sections(path, client):
            written.append(path)
    for path in written:
        print(f"wrote {path}")
    return {"reports": float(len(written))}

"""A job's results written once: into its own folder (each file an MLflow artifact) and, given the
experiment's `publish_dir`, into the repo's experiment folder that `make report` and the README cite
(the run is then tagged `trn.published`, so the report finds the run behind the folder)."""

from __future__ import annotations

from collections.abc import Collection, Mapping
from pathlib import Path
from typing import Any

import matplotlib.pyplot as plt
import pandas as pd

from trn.config import job_dir

#: A table: a DataFrame written without its index, or (DataFrame, keyword arguments of `to_csv`).
Table = pd.DataFrame | tuple[pd.DataFrame, Mapping[str, Any]]


def _write(path: Path, content) -> None:
    if isinstance(content, plt.Figure):
        content.savefig(path, dpi=110)
    elif isinstance(content, pd.DataFrame):
        content.to_csv(path, index=False)
    elif isinstance(content, tuple):
        frame, kwargs = content
        frame.to_csv(path, **dict(kwargs))
    else:
        path.write_text(str(content))


def publish(tracker, publish_dir: str | Path | None, files: Mapping[str, plt.Figure | Table | str],
            job_only: Collection[str] = (), publish_only: Collection[str] = ()) -> Path:  # fmt: skip
    """Write `files` (name -> figure, table or text) into the job's folder and log each; also into
    `publish_dir`. Names in `job_only` stay in the job's folder; names in `publish_only` (e.g. the
    metrics.json the job writes itself) go to `publish_dir` only. Closes the figures. Returns the job's
    folder."""
    out = job_dir()
    targets = [out] + ([Path(publish_dir)] if publish_dir else [])
    for target in targets:
        target.mkdir(parents=True, exist_ok=True)
        for name, content in files.items():
            if name not in (publish_only if target is out else job_only):
                _write(target / name, content)
    for name in files:
        if name not in publish_only:
            tracker.log_artifact(out / name)
    if publish_dir:
        tracker.set_tags({"trn.published": "1", "trn.publish_dir": str(publish_dir)})
    for content in files.values():
        if isinstance(content, plt.Figure):
            plt.close(content)
    return out

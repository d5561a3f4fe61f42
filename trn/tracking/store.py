"""The MLflow store: which URI, first-time creation without races, experiments, config as params."""

from __future__ import annotations

import fcntl
import os
import subprocess
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

from trn import REPO_ROOT

# MLflow's limits (mlflow.utils.validation); kept here so importing this module stays cheap.
MAX_PARAM_VALUE = 6000
MAX_KEY = 250
PARAMS_PER_BATCH = 100
METRICS_PER_BATCH = 1000


def resolve_uri(configured: str) -> str:
    """MLFLOW_TRACKING_URI in the environment (a team server, a CI store) wins over the config."""
    return os.environ.get("MLFLOW_TRACKING_URI") or configured


def is_remote(uri: str) -> bool:
    return uri.split(":", 1)[0] in {"http", "https", "databricks"}


def sqlite_path(uri: str) -> Path | None:
    prefix = "sqlite:///"
    return Path(uri[len(prefix) :]) if uri.startswith(prefix) else None


@contextmanager
def store_lock(uri: str) -> Iterator[None]:
    """Serialise first contact with a local SQLite store across processes.

    MLflow creates the schema on first connection; two joblib workers doing so at once race
    ("table already exists"). An flock on a file beside the database makes them take turns.
    """
    db = sqlite_path(uri)
    if db is None:
        yield
        return
    db.parent.mkdir(parents=True, exist_ok=True)
    with open(db.parent / (db.name + ".lock"), "w") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def client_for(uri: str):
    """An MlflowClient whose store exists (created under the lock if it did not)."""
    from mlflow.tracking import MlflowClient

    with store_lock(uri):
        client = MlflowClient(tracking_uri=uri)
        client.search_experiments(max_results=1)  # forces schema creation/migration now, under the lock
    return client


#: The tag of a child run naming its parent (a sweep's run), MLflow's own.
PARENT_TAG = "mlflow.parentRunId"
#: MLflow 3's UI opens an experiment on the pages of its kind: trn's are model training (runs, metrics,
#: charts), not GenAI traces. The UI's own values: `custom_model_development` | `genai_development`.
EXPERIMENT_KIND_TAG, EXPERIMENT_KIND = "mlflow.experimentKind", "custom_model_development"


def experiment_id(client, uri: str, name: str, artifact_location: str | None) -> str:
    """Get or create the experiment, of MLflow's model-training kind; a concurrent creator is not an error."""
    from mlflow.exceptions import MlflowException

    with store_lock(uri):
        exp = client.get_experiment_by_name(name)
        if exp is not None:
            if exp.lifecycle_stage == "deleted":
                raise RuntimeError(
                    f"MLflow experiment '{name}' is deleted in {uri}; restore it "
                    f"(mlflow experiments restore) or choose another `name=`"
                )
            if EXPERIMENT_KIND_TAG not in exp.tags:  # made before trn set the kind
                client.set_experiment_tag(exp.experiment_id, EXPERIMENT_KIND_TAG, EXPERIMENT_KIND)
            return exp.experiment_id
        location = None
        if artifact_location and not is_remote(uri):
            location = (Path(artifact_location).expanduser().resolve() / _safe(name)).as_uri()
        try:
            return client.create_experiment(name, artifact_location=location,
                                            tags={EXPERIMENT_KIND_TAG: EXPERIMENT_KIND})  # fmt: skip
        except MlflowException:
            exp = client.get_experiment_by_name(name)
            if exp is None:
                raise
            return exp.experiment_id


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name) or "default"


def flatten(tree: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """Nested config -> (dotted key, leaf) pairs; an empty mapping is a leaf so it is not lost."""
    for key, value in tree.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            yield from flatten(value, dotted + ".")
        else:
            yield dotted, value


def param_value(value: Any) -> str:
    text = "null" if value is None else str(value)
    return text if len(text) <= MAX_PARAM_VALUE else text[: MAX_PARAM_VALUE - 3] + "..."


def chunks(items: list, size: int) -> Iterator[list]:
    for start in range(0, len(items), size):
        yield items[start : start + size]


def git_tags() -> dict[str, str]:
    """Commit and dirty flag of the repo, so a run says which code made it."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True, timeout=5)
        if commit.returncode != 0:
            return {}
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"],
            cwd=REPO_ROOT,
            capture_output=True,
            text=True,
            timeout=5,
        )
        return {
            "mlflow.source.git.commit": commit.stdout.strip(),
            "trn.git_dirty": str(bool(dirty.stdout.strip())),
        }
    except (OSError, subprocess.SubprocessError):
        return {}

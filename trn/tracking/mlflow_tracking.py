"""MLflow backend: a run per job (config as params, .hydra folder, metrics, traceback on failure),
a parent run per multirun with each job's run nested under it."""

from __future__ import annotations

import json
import logging
import os
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from omegaconf import DictConfig, OmegaConf

from trn.config import hydra_config
from trn.tracking import store
from trn.tracking.base import Tracking, numeric_metrics

log = logging.getLogger(__name__)

#: Written by the sweep's parent process into the sweep folder; read by every job of the sweep,
#: wherever the launcher runs it (a loky worker, a SLURM node with the same filesystem).
SWEEP_FILE = ".mlflow_sweep.json"


class NoTracking(Tracking):
    """``logger=none``: nothing recorded; the job still writes metrics.json and traceback.txt."""


class MlflowTracking(Tracking):
    def __init__(self, tracking_uri: str, experiment_name: str, artifact_location: str | None = None):
        self.uri = store.resolve_uri(tracking_uri)
        self.experiment_name = str(experiment_name)
        self.artifact_location = artifact_location

    # -- one job ---------------------------------------------------------------------------------
    def start_job(self, cfg: DictConfig, output_dir: Path) -> MlflowJobTracker:
        from mlflow.entities import Param

        client = store.client_for(self.uri)
        hydra = hydra_config()
        sweep = _read_sweep_file(hydra)
        if sweep is not None:
            exp_id, parent = sweep["experiment_id"], sweep["run_id"]
        else:
            exp_id, parent = (
                store.experiment_id(client, self.uri, self.experiment_name, self.artifact_location),
                None,
            )

        tags = _job_tags(cfg, hydra, output_dir)
        if parent is not None:
            tags[store.PARENT_TAG] = parent
        run = client.create_run(exp_id, tags=tags, run_name=tags.pop("mlflow.runName"))
        run_id = run.info.run_id

        params = _config_params(cfg, hydra)
        for batch in store.chunks(params, store.PARAMS_PER_BATCH):
            client.log_batch(run_id, params=[Param(k, v) for k, v in batch])
        hydra_dir = output_dir / ".hydra"
        if hydra_dir.is_dir():
            client.log_artifacts(run_id, str(hydra_dir), artifact_path="hydra")
        log.info("MLflow run %s (experiment '%s') in %s", run_id, self.experiment_name, self.uri)
        return MlflowJobTracker(client, run_id)

    # -- a multirun ------------------------------------------------------------------------------
    def start_sweep(self, config: DictConfig) -> None:
        client = store.client_for(self.uri)
        exp_id = store.experiment_id(client, self.uri, self.experiment_name, self.artifact_location)
        sweep_dir = Path(str(config.hydra.sweep.dir))
        overrides = list(config.hydra.overrides.task)
        tags = {
            "trn.sweep_dir": str(sweep_dir),
            "trn.overrides": " ".join(overrides),
            "trn.launcher": str(config.hydra.runtime.choices.get("hydra/launcher", "basic")),
            "trn.sweeper": str(config.hydra.runtime.choices.get("hydra/sweeper", "basic")),
            "trn.role": "sweep",
            **store.git_tags(),
        }
        run = client.create_run(exp_id, tags=tags, run_name=f"{self.experiment_name} sweep {sweep_dir.name}")
        sweep_dir.mkdir(parents=True, exist_ok=True)
        tmp = sweep_dir / (SWEEP_FILE + f".{os.getpid()}")
        tmp.write_text(json.dumps({"run_id": run.info.run_id, "experiment_id": exp_id, "uri": self.uri}))
        tmp.replace(sweep_dir / SWEEP_FILE)
        log.info("MLflow parent run %s for sweep %s", run.info.run_id, sweep_dir)

    def end_sweep(self, config: DictConfig, killed: bool = False) -> None:
        sweep_dir = Path(str(config.hydra.sweep.dir))
        info = _load_sweep(sweep_dir)
        if info is None:
            return
        client = store.client_for(self.uri)
        parent = client.get_run(info["run_id"])
        if parent.info.status != "RUNNING":
            return
        children = client.search_runs(
            [info["experiment_id"]],
            filter_string=f"tags.`{store.PARENT_TAG}` = '{info['run_id']}'",
            max_results=50000,
        )
        killed = killed or any(r.info.status == "KILLED" for r in children)
        unfinished = [r for r in children if r.info.status == "RUNNING"]
        if killed:  # the jobs a killed launcher leaves behind ran with it (a job finishing later still says so)
            for r in unfinished:
                client.set_terminated(r.info.run_id, status="KILLED")
        failed = sum(r.info.status in ("FAILED", "KILLED") for r in children) + (len(unfinished) if killed else 0)
        client.log_metric(info["run_id"], "n_jobs", len(children))
        client.log_metric(info["run_id"], "n_failed", failed)
        multirun_yaml = sweep_dir / "multirun.yaml"
        if multirun_yaml.is_file():
            client.log_artifact(info["run_id"], str(multirun_yaml), artifact_path="hydra")
        status = "KILLED" if killed else "FINISHED" if children and not failed and not unfinished else "FAILED"
        client.set_terminated(info["run_id"], status=status)


class MlflowJobTracker:
    """What a task gets to log with; also finishes or fails the run for the job lifecycle."""

    def __init__(self, client, run_id: str):
        self.client = client
        self.run_id = run_id

    def log_metrics(self, metrics: Mapping[str, Any], step: int | None = None) -> None:
        from mlflow.entities import Metric

        now = int(time.time() * 1000)
        items = [Metric(k[: store.MAX_KEY], v, now, step or 0) for k, v in numeric_metrics(metrics).items()]
        for batch in store.chunks(items, store.METRICS_PER_BATCH):
            self.client.log_batch(self.run_id, metrics=batch)

    def log_artifact(self, path: str | Path, artifact_path: str | None = None) -> None:
        path = Path(path)
        if path.is_dir():
            self.client.log_artifacts(self.run_id, str(path), artifact_path=artifact_path)
        else:
            self.client.log_artifact(self.run_id, str(path), artifact_path=artifact_path)

    def log_figure(self, figure: Any, artifact_file: str) -> None:
        self.client.log_figure(self.run_id, figure, artifact_file)

    def set_tags(self, tags: Mapping[str, Any]) -> None:
        for key, value in tags.items():
            self.client.set_tag(self.run_id, key, str(value))

    def finish(self, output_dir: Path) -> None:
        for name in ["metrics.json", *sorted(p.name for p in output_dir.glob("*.log"))]:
            if (output_dir / name).is_file():
                self.client.log_artifact(self.run_id, str(output_dir / name))
        self.client.set_terminated(self.run_id, status="FINISHED")

    def fail(self, exc: BaseException, traceback_file: Path | None, status: str) -> None:
        self.client.set_tag(self.run_id, "trn.error", f"{type(exc).__name__}: {exc}"[:5000])
        if traceback_file is not None and traceback_file.is_file():
            self.client.log_artifact(self.run_id, str(traceback_file))
        self.client.set_terminated(self.run_id, status=status)


def _load_sweep(sweep_dir: Path) -> dict | None:
    path = sweep_dir / SWEEP_FILE
    return json.loads(path.read_text()) if path.is_file() else None


def _read_sweep_file(hydra) -> dict | None:
    from hydra.types import RunMode

    if hydra is None or hydra.mode != RunMode.MULTIRUN:
        return None
    info = _load_sweep(Path(hydra.sweep.dir))
    if info is None:
        log.warning("multirun job without a parent MLflow run (no %s in %s)", SWEEP_FILE, hydra.sweep.dir)
    return info


def _job_tags(cfg: DictConfig, hydra, output_dir: Path) -> dict[str, str]:
    name = str(cfg.get("name", "trn"))
    tags = {
        "mlflow.runName": name,
        "mlflow.source.name": "python -m trn.run",
        "trn.output_dir": str(output_dir),
    }
    if hydra is not None:
        overrides = list(hydra.overrides.task)
        tags["trn.overrides"] = " ".join(overrides)
        tags["trn.task"] = str(hydra.runtime.choices.get("task", ""))
        if hydra.runtime.choices.get("experiment"):
            tags["trn.experiment"] = str(hydra.runtime.choices["experiment"])
        if hydra.mode is not None and hydra.mode.name == "MULTIRUN":
            tags["trn.job_num"] = str(hydra.job.num)
            tags["mlflow.runName"] = f"{name}#{hydra.job.num} {' '.join(overrides)}".strip()
    tags.update(store.git_tags())
    tags.update({str(k): str(v) for k, v in (cfg.get("tags") or {}).items()})
    return tags


def _config_params(cfg: DictConfig, hydra) -> list[tuple[str, str]]:
    try:
        tree = OmegaConf.to_container(cfg, resolve=True)
    except Exception as exc:  # an unresolvable interpolation must not hide the task's own error
        log.warning("logging the unresolved config as params: %s", exc)
        tree = OmegaConf.to_container(cfg, resolve=False)
    params = {k[: store.MAX_KEY]: store.param_value(v) for k, v in store.flatten(tree)}
    if hydra is not None:
        for group, choice in hydra.runtime.choices.items():
            if not str(group).startswith("hydra/") or group in ("hydra/launcher", "hydra/sweeper"):
                # A group placed elsewhere (`/detector@baseline: hough` in a task) is keyed `detector@task.baseline`;
                # MLflow allows no `@` in a key.
                params[f"choice.{str(group).replace('@', ':')}"[: store.MAX_KEY]] = store.param_value(choice)
    return sorted(params.items())

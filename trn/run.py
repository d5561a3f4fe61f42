"""``python -m trn.run``: the one entry point. Composes ``conf/run.yaml``, runs ``cfg.task`` inside an
MLflow run and returns the configured objective, so any Hydra sweeper can optimise it.

    python -m trn.run task=info
    python -m trn.run +experiment=mc_5km
    python -m trn.run -m task=info hydra/launcher=joblib +seed=1,2
"""

from __future__ import annotations

import importlib.util
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import hydra
import matplotlib
from hydra.utils import instantiate
from omegaconf import DictConfig

from trn.config import job_dir, register_resolvers
from trn.config_check import check_config, check_targets
from trn.tracking.base import numeric_metrics, raise_on_sigterm, write_metrics

register_resolvers()
matplotlib.use("Agg")  # jobs are headless: figures go to files and MLflow (the one place the backend is set)

# Launchers that come from optional plugins: the module to find and the extra that installs it.
LAUNCHER_PLUGINS = {
    "joblib": ("hydra_plugins.hydra_joblib_launcher", None),
    "submitit_slurm": ("hydra_plugins.hydra_submitit_launcher", "slurm"),
    "submitit_local": ("hydra_plugins.hydra_submitit_launcher", "slurm"),
    "trn_slurm": ("hydra_plugins.hydra_submitit_launcher", "slurm"),
    "trn_ray": ("hydra_plugins.hydra_ray_launcher", "ray"),
    "ray": ("hydra_plugins.hydra_ray_launcher", "ray"),
    "ray_aws": ("hydra_plugins.hydra_ray_launcher", "ray"),
}


@hydra.main(version_base="1.3", config_path="../conf", config_name="run")
def main(cfg: DictConfig) -> float | None:
    check_targets(cfg)  # before anything is built, the tracker included: only allowed packages' callables
    output_dir = job_dir()
    raise_on_sigterm()  # the MLflow run is marked KILLED, saved results stay
    tracking = instantiate(cfg.logger)
    with tracking.job_run(cfg, output_dir) as tracker:
        check_config(cfg)  # a wrong key or type is refused by name before anything runs
        task = instantiate(cfg.task)
        metrics = task(cfg=cfg, tracker=tracker)
        if not isinstance(metrics, Mapping):
            raise TypeError(f"task {cfg.task._target_} returned {type(metrics).__name__}, not a dict of metrics")
        write_metrics(metrics, Path(output_dir))
        tracker.log_metrics(metrics)
        return objective_value(metrics, cfg.get("objective"))


def objective_value(metrics: Mapping[str, Any], objective: str | None) -> float | None:
    if objective is None:
        return None
    values = numeric_metrics(metrics)
    if objective not in values:
        raise KeyError(f"objective={objective!r} is not among the task's metrics: {sorted(values)}")
    return values[objective]


def missing_launcher(argv: list[str]) -> str | None:
    """A clear message when `hydra/launcher=X` names a plugin that is not installed."""
    for arg in argv:
        if arg.startswith("hydra/launcher="):
            choice = arg.split("=", 1)[1]
            module, extra = LAUNCHER_PLUGINS.get(choice, (None, None))
            if module and importlib.util.find_spec(module.split(".")[0]) and importlib.util.find_spec(module):
                return None
            if module:
                how = f"pip install -e '.[{extra}]'" if extra else "make install"
                return f"trn: hydra/launcher={choice} needs the plugin {module.split('.')[-1]}: {how}"
    return None


def cli() -> None:
    problem = missing_launcher(sys.argv[1:])
    if problem:
        print(problem, file=sys.stderr)
        raise SystemExit(2)
    main()


if __name__ == "__main__":
    cli()

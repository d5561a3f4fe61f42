"""What tracking costs a job: `python -m trn.run task=info` with the MLflow logger vs `logger=none`,
run alternately in fresh processes on a fresh store, plus the in-process cost of one tracked job."""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from omegaconf import OmegaConf

from trn import REPO_ROOT


def _job_seconds(logger: str, output_dir: Path) -> float:
    env = {k: v for k, v in os.environ.items() if not k.startswith("MLFLOW_")}
    env["TRN_OUTPUT_DIR"] = str(output_dir)
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, "-m", "trn.run", "task=info", f"logger={logger}"],
        cwd=REPO_ROOT,
        env=env,
        check=True,
        capture_output=True,
    )
    return time.perf_counter() - start


def _in_process_seconds(output_dir: Path, jobs: int) -> tuple[float, float]:
    """Seconds per job of the MLflow lifecycle (create run, params, .hydra artifacts, metrics, finish)
    and of the no-tracking lifecycle, around an empty task."""
    from trn.tracking import MlflowTracking, NoTracking

    cfg = OmegaConf.create({"name": "bench", "task": {"a": 1, "b": [1, 2]}, "paths": {"x": str(output_dir)}})
    hydra_dir = output_dir / "job" / ".hydra"
    hydra_dir.mkdir(parents=True, exist_ok=True)
    (hydra_dir / "config.yaml").write_text(OmegaConf.to_yaml(cfg))
    tracked = MlflowTracking(f"sqlite:///{output_dir / 'inproc.db'}", "bench", str(output_dir / "art"))
    untracked = NoTracking()
    with tracked.job_run(cfg, output_dir / "job") as t:  # warm-up: creates the store
        t.log_metrics({"m": 1.0})
    timings = {}
    for name, backend in (("mlflow", tracked), ("none", untracked)):
        start = time.perf_counter()
        for i in range(jobs):
            with backend.job_run(cfg, output_dir / "job") as t:
                t.log_metrics({"m": float(i), "n": 2.0})
        timings[name] = (time.perf_counter() - start) / jobs
    return timings["mlflow"], timings["none"]


def run(repeats: int = 3, jobs: int = 20) -> dict[str, float]:
    os.environ.pop("MLFLOW_TRACKING_URI", None)
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        _job_seconds("mlflow", tmp / "warm")  # first contact creates the store: not part of a job's cost
        with_mlflow, without = [], []
        for _ in range(repeats):  # alternate, so drift in machine load hits both alike
            with_mlflow.append(_job_seconds("mlflow", tmp / "warm"))
            without.append(_job_seconds("none", tmp / "warm"))
        per_job_mlflow, per_job_none = _in_process_seconds(tmp / "inproc", jobs)

    t_ml, t_none = statistics.median(with_mlflow), statistics.median(without)
    print("tracking: `python -m trn.run task=info`, median of", repeats, "fresh processes each")
    print(f"  logger=mlflow {t_ml:6.2f} s   logger=none {t_none:6.2f} s   ratio {t_ml / t_none:5.2f}x")
    print(f"  in-process lifecycle of one tracked job: {per_job_mlflow * 1e3:7.1f} ms"
          f"  (untracked {per_job_none * 1e3:.2f} ms)")  # fmt: skip
    return {
        "job_seconds_mlflow": t_ml,
        "job_seconds_none": t_none,
        "job_ratio": t_ml / t_none,
        "tracked_job_lifecycle_ms": per_job_mlflow * 1e3,
    }

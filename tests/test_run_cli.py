"""`python -m trn.run` end to end: a real job, a real SQLite MLflow store, real Hydra folders."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.conftest import all_runs, run_trn
from trn.run import missing_launcher, objective_value


def test_info_job_is_one_finished_mlflow_run(outdir: Path, client):
    proc = run_trn("task=info", "+tags.note=smoke", output_dir=outdir)
    assert proc.returncode == 0, proc.stderr
    assert "torch" in proc.stdout and "segmentation-models-pytorch" in proc.stdout

    (run,) = all_runs(client())
    assert run.info.status == "FINISHED"
    assert run.data.params["task.require_cuda"] == "False"
    assert run.data.params["choice.task"] == "info"
    assert run.data.tags["note"] == "smoke"
    assert run.data.metrics["cpu_count"] >= 1
    job_dir = Path(run.data.tags["trn.output_dir"])
    assert job_dir.is_relative_to(outdir / "runs")
    assert json.loads((job_dir / "metrics.json").read_text())["cpu_count"] == run.data.metrics["cpu_count"]

    artifacts = {a.path for a in client().list_artifacts(run.info.run_id, "hydra")}
    assert {"hydra/config.yaml", "hydra/overrides.yaml", "hydra/hydra.yaml"} <= artifacts
    assert (outdir / "mlartifacts").is_dir(), "artifacts of a local store live under outputs/"


def test_failing_task_leaves_failed_run_traceback_and_message(outdir: Path, client):
    proc = run_trn("task=info", "task.require=[json,no_such_module_xyz]", output_dir=outdir)
    assert proc.returncode != 0
    (summary,) = [line for line in proc.stderr.splitlines() if line.startswith("trn: job 'info' failed")]
    assert "ModuleNotFoundError" in summary and "no_such_module_xyz" in summary

    (run,) = all_runs(client())
    assert run.info.status == "FAILED"
    assert "no_such_module_xyz" in run.data.tags["trn.error"]
    tb = client().download_artifacts(run.info.run_id, "traceback.txt", str(outdir / "dl"))
    text = Path(tb).read_text()
    assert "Traceback" in text and "check_imports" in text


def test_env_tracking_uri_wins_over_config(outdir: Path, tmp_path: Path):
    from mlflow.tracking import MlflowClient

    other = f"sqlite:///{tmp_path / 'team.db'}"
    proc = run_trn("task=info", output_dir=outdir, MLFLOW_TRACKING_URI=other)
    assert proc.returncode == 0, proc.stderr
    assert not (outdir / "mlflow.db").exists()
    assert len(all_runs(MlflowClient(other))) == 1


def test_logger_none_tracks_nothing_but_keeps_metrics(outdir: Path):
    proc = run_trn("task=info", "logger=none", output_dir=outdir)
    assert proc.returncode == 0, proc.stderr
    assert not (outdir / "mlflow.db").exists()
    (metrics,) = outdir.glob("runs/*/*/metrics.json")
    assert json.loads(metrics.read_text())["modules_checked"] == 0


def test_config_typo_names_the_key(outdir: Path):
    proc = run_trn("task=info", "task.requir=[numpy]", output_dir=outdir)
    assert proc.returncode != 0
    assert "requir" in proc.stderr


def test_unknown_experiment_lists_the_available_ones(outdir: Path):
    proc = run_trn("+experiment=no_such_experiment", output_dir=outdir)
    assert proc.returncode != 0
    assert "no_such_experiment" in proc.stderr and "env_check" in proc.stderr


def test_objective_is_taken_from_metrics():
    assert objective_value({"a": 1, "b": 2.5, "label": "x"}, "b") == 2.5
    assert objective_value({"a": 1}, None) is None
    with pytest.raises(KeyError, match=r"objective='c'.*\['a'\]"):
        objective_value({"a": 1, "label": "x"}, "c")


def test_objective_returned_from_a_real_job(outdir: Path):
    proc = run_trn("task=info", "objective=cpu_count", "logger=none", output_dir=outdir)
    assert proc.returncode == 0, proc.stderr
    bad = run_trn("task=info", "objective=not_a_metric", "logger=none", output_dir=outdir)
    assert bad.returncode != 0 and "objective='not_a_metric'" in bad.stderr


def test_missing_launcher_plugin_gets_an_install_hint(monkeypatch):
    import importlib.util

    assert missing_launcher(["task=info", "hydra/launcher=joblib"]) is None  # installed with trn
    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec", lambda name, *a: None if "ray" in name else real(name, *a))
    msg = missing_launcher(["hydra/launcher=ray"])
    assert msg is not None and "pip install -e '.[ray]'" in msg


def test_wrong_types_and_unknown_keys_are_refused_by_name_before_anything_runs(outdir):
    from trn.bench.navigation import _compose
    from trn.config_check import ConfigTypeError, check_config

    check_config(_compose(["+experiment=mc_5km"]))  # the shipped experiments pass
    cases = {"task.n_trials=abc": "task.n_trials='abc': expected int",
             "filter.adaptive_r=3": "filter.adaptive_r=3: expected bool",
             "+matcher.tau=3": "matcher.tau: not a setting of trn.match.HungarianMatcher",
             "measurement.sigma_px=[1]": "measurement.sigma_px=[1]: expected float"}  # fmt: skip
    for override, message in cases.items():
        with pytest.raises(ConfigTypeError) as err:
            check_config(_compose(["+experiment=mc_5km", override]))
        assert message in str(err.value)
    proc = run_trn("+experiment=mc_5km", "task.n_trials=many", output_dir=outdir)
    assert proc.returncode != 0 and "task.n_trials='many': expected int" in proc.stderr
    assert not list(outdir.glob("cache/datasets/*")), "nothing should have been computed"


def test_a_config_cannot_build_callables_outside_the_allowed_packages(outdir, tmp_path):
    marker = tmp_path / "pwned"
    proc = run_trn("task=info", "task._target_=os.system", f"+task.command=touch {marker}", output_dir=outdir)
    assert proc.returncode != 0 and "task._target_='os.system': not an allowed target" in proc.stderr
    assert not marker.exists()
    proc = run_trn("task=info", "logger._target_=subprocess.call", output_dir=outdir)
    assert proc.returncode != 0 and "logger._target_='subprocess.call'" in proc.stderr

"""The store helpers: race-free first creation, env precedence, config flattening, resolvers."""

from __future__ import annotations

import multiprocessing as mp
from pathlib import Path

import pytest
from omegaconf import OmegaConf

from trn.config import register_resolvers
from trn.tracking import store


def _create_experiment(uri: str, barrier) -> str:
    barrier.wait()  # all processes hit the brand-new database at once
    client = store.client_for(uri)
    return store.experiment_id(client, uri, "race", None)


def test_parallel_first_contact_with_new_sqlite_store(tmp_path: Path):
    uri = f"sqlite:///{tmp_path / 'new' / 'mlflow.db'}"
    ctx = mp.get_context("spawn")
    with ctx.Manager() as manager:
        barrier = manager.Barrier(4)
        with ctx.Pool(4) as pool:
            ids = pool.starmap(_create_experiment, [(uri, barrier)] * 4)
    assert len(set(ids)) == 1


def test_env_uri_wins(monkeypatch):
    monkeypatch.delenv("MLFLOW_TRACKING_URI", raising=False)
    assert store.resolve_uri("sqlite:///a.db") == "sqlite:///a.db"
    monkeypatch.setenv("MLFLOW_TRACKING_URI", "http://127.0.0.1:5000")
    assert store.resolve_uri("sqlite:///a.db") == "http://127.0.0.1:5000"


def test_flatten_keeps_empty_groups_and_truncates_long_values():
    flat = dict(store.flatten({"a": {"b": 1, "c": {}}, "d": [1, 2]}))
    assert flat == {"a.b": 1, "a.c": {}, "d": [1, 2]}
    long = store.param_value("x" * 10_000)
    assert len(long) == store.MAX_PARAM_VALUE and long.endswith("...")
    assert store.param_value(None) == "null"


def test_uid_is_stable_within_a_config_and_differs_between_configs():
    register_resolvers()
    a = OmegaConf.create({"x": "${trn.uid:}", "y": "${trn.uid:}"})
    b = OmegaConf.create({"x": "${trn.uid:}"})
    assert a.x == a.y and len(a.x) == 6 and int(a.x, 16) >= 0  # one stamp per config: six hex digits
    assert a.x != b.x


def test_choice_resolver_reads_the_config_hydra_node():
    register_resolvers()
    cfg = OmegaConf.create({"hydra": {"runtime": {"choices": {"task": "info"}}}, "name": "${trn.choice:task}"})
    assert cfg.name == "info"


@pytest.mark.slow
def test_a_job_logs_to_a_postgresql_tracking_store(outdir):
    """The team set-up: Debian's PostgreSQL on loopback as the MLflow store, reached via MLFLOW_TRACKING_URI."""
    import glob
    import os
    import shutil
    import subprocess
    import tempfile

    from mlflow.tracking import MlflowClient

    from tests.conftest import free_port, run_trn

    pytest.importorskip("psycopg2", reason="pip install psycopg2-binary")
    bins = sorted(glob.glob("/usr/lib/postgresql/*/bin/initdb"))
    if not bins:
        pytest.skip("no PostgreSQL server binaries (apt install postgresql)")
    bindir = os.path.dirname(bins[-1])
    as_pg = ["runuser", "-u", "postgres", "--"] if os.geteuid() == 0 else []  # the server refuses to run as root
    data = tempfile.mkdtemp(prefix="trn-pg-")
    if as_pg:
        shutil.chown(data, "postgres", "postgres")
    port = free_port()
    subprocess.run([*as_pg, f"{bindir}/initdb", "-D", data, "-A", "trust", "-U", "trn"], check=True,
                   capture_output=True)  # fmt: skip
    options = f"-p {port} -k {data} -c listen_addresses=127.0.0.1"
    subprocess.run([*as_pg, f"{bindir}/pg_ctl", "-D", data, "-w", "-l", f"{data}/log", "-o", options, "start"],
                   check=True, capture_output=True)  # fmt: skip
    try:
        uri = f"postgresql+psycopg2://trn@127.0.0.1:{port}/postgres"
        proc = run_trn("task=info", output_dir=outdir, MLFLOW_TRACKING_URI=uri)
        assert proc.returncode == 0, proc.stderr[-3000:]
        client = MlflowClient(tracking_uri=uri)
        exp = client.get_experiment_by_name("info")
        (run,) = client.search_runs([exp.experiment_id])
        assert run.info.status == "FINISHED" and "trn.overrides" in run.data.tags
        assert not (outdir / "mlflow.db").exists()  # the environment's store won over the local SQLite
    finally:
        subprocess.run([*as_pg, f"{bindir}/pg_ctl", "-D", data, "-m", "fast", "stop"], capture_output=True)
        shutil.rmtree(data, ignore_errors=True)


def test_a_group_placed_at_another_package_is_logged_as_a_valid_param(tmp_path):
    # eval_detector's `/detector@baseline: hough` shows in Hydra's choices as `detector@task.baseline`.
    from mlflow.entities import Param
    from mlflow.tracking import MlflowClient

    from trn.tracking.mlflow_tracking import _config_params

    choices = {"detector@task.baseline": "hough", "task": "eval_detector", "hydra/launcher": "basic",
               "hydra/output": "default"}  # fmt: skip
    hydra = OmegaConf.create({"runtime": {"choices": choices}})
    params = dict(_config_params(OmegaConf.create({"name": "x"}), hydra))
    assert params["choice.detector:task.baseline"] == "hough" and params["choice.task"] == "eval_detector"
    assert "choice.hydra/output" not in params and params["choice.hydra/launcher"] == "basic"
    client = MlflowClient(tracking_uri=f"sqlite:///{tmp_path / 'mlflow.db'}")
    run = client.create_run(client.create_experiment("x"))
    client.log_batch(run.info.run_id, params=[Param(k, v) for k, v in params.items()])  # MLflow refuses a bad key
    assert client.get_run(run.info.run_id).data.params["choice.detector:task.baseline"] == "hough"

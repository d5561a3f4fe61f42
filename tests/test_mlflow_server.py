"""The MLflow UI's backend, for real: `mlflow server` on 127.0.0.1 over a store a real job wrote."""

from __future__ import annotations

import json
from pathlib import Path

import requests

from tests.conftest import mlflow_server, run_trn, sqlite_uri


def test_server_serves_the_run_its_metrics_and_artifacts(outdir: Path, tmp_path: Path):
    proc = run_trn("task=info", "+tags.purpose=server-test", output_dir=outdir)
    assert proc.returncode == 0, proc.stderr

    with mlflow_server(sqlite_uri(outdir), tmp_path / "server.log") as base:
        api = f"{base}/api/2.0/mlflow"
        exp = requests.get(f"{api}/experiments/get-by-name", params={"experiment_name": "info"}, timeout=30)
        assert exp.ok, exp.text
        exp_id = exp.json()["experiment"]["experiment_id"]
        found = requests.post(f"{api}/runs/search", json={"experiment_ids": [exp_id]}, timeout=30)
        assert found.ok, found.text
        (run,) = found.json()["runs"]
        assert run["info"]["status"] == "FINISHED"
        tags = {t["key"]: t["value"] for t in run["data"]["tags"]}
        assert tags["purpose"] == "server-test"
        metrics = {m["key"]: m["value"] for m in run["data"]["metrics"]}
        assert metrics["cpu_count"] >= 1 and "torch_threads" in metrics

        # The UI reads artifacts through the server too.
        art = requests.get(
            f"{base}/get-artifact",
            params={"path": "metrics.json", "run_uuid": run["info"]["run_id"]},
            timeout=30,
        )
        assert art.ok, art.text
        assert json.loads(art.text)["cpu_count"] == metrics["cpu_count"]

"""Shared helpers: run `python -m trn.run` for real in a subprocess, against a store under tmp_path."""

from __future__ import annotations

import os
import subprocess
import sys
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent


def trn_env(output_dir: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith(("MLFLOW_", "HYDRA_"))}
    env["TRN_OUTPUT_DIR"] = str(output_dir)
    env.update(extra)
    return env


def run_trn(*args: str, output_dir: Path, timeout: float = 300, **env: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "trn.run", *args],
        cwd=REPO,
        env=trn_env(output_dir, **env),
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def sqlite_uri(output_dir: Path) -> str:
    return f"sqlite:///{output_dir / 'mlflow.db'}"


@pytest.fixture
def outdir(tmp_path: Path) -> Path:
    return tmp_path / "outputs"


@pytest.fixture
def client(outdir: Path):
    """An MlflowClient on the store the runs of a test write to (created lazily by the first run)."""
    from mlflow.tracking import MlflowClient

    return lambda: MlflowClient(tracking_uri=sqlite_uri(outdir))


def all_runs(client) -> list:
    runs = []
    for exp in client.search_experiments():
        runs += client.search_runs([exp.experiment_id], max_results=1000)
    return runs


def free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextmanager
def mlflow_server(store_uri: str, log_path: Path, timeout: float = 120) -> Iterator[str]:
    """A real `mlflow server` on 127.0.0.1 and a free port; yields its base URL, stops it after."""
    import requests

    port = free_port()
    base = f"http://127.0.0.1:{port}"
    cmd = [sys.executable, "-m", "mlflow", "server", "--backend-store-uri", store_uri,
           "--host", "127.0.0.1", "--port", str(port), "--workers", "1"]  # fmt: skip
    with open(log_path, "w") as log:
        server = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT)
        try:
            deadline = time.monotonic() + timeout
            while True:
                assert server.poll() is None, log_path.read_text()
                try:
                    if requests.get(f"{base}/health", timeout=2).ok:
                        break
                except (requests.ConnectionError, requests.Timeout):  # not up yet, or slow on a loaded machine
                    pass
                assert time.monotonic() < deadline, f"mlflow server did not come up: {log_path.read_text()}"
                time.sleep(0.5)
            yield base
        finally:
            server.terminate()
            try:
                server.wait(timeout=20)
            except subprocess.TimeoutExpired:
                server.kill()
                server.wait()

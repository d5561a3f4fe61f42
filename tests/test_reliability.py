"""Nothing lost: an interrupted Monte Carlo is marked KILLED, keeps its finished trials, and a restart runs
only the missing ones and gives the statistics of an uninterrupted run. Faults stay bounded."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import REPO, all_runs, run_trn, trn_env

MC = ["+experiment=mc_5km", "measurement=simulated", "world=synthetic_tiny", "task.n_trials=10", "task.n_jobs=1",
      "task.frames=150", "task.publish_dir=null"]  # fmt: skip
VOLATILE = {"trials_run", "mc_seconds", "trials_per_s"}


def _latest_metrics(outdir):
    paths = sorted(outdir.glob("runs/*/*mc_5km/metrics.json"), key=lambda p: p.stat().st_mtime)
    return json.loads(paths[-1].read_text())


@pytest.mark.slow  # 64 s: a Monte Carlo killed and resumed in subprocesses; `make test-slow` (CI runs it)
def test_killed_monte_carlo_resumes_only_the_missing_trials(outdir, client):
    proc = subprocess.Popen([sys.executable, "-m", "trn.run", *MC], cwd=REPO, env=trn_env(outdir),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and len(list(outdir.glob("cache/mc/*/trial_*.parquet"))) < 3:
        assert proc.poll() is None, proc.communicate()[1][-3000:]
        time.sleep(0.2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode != 0 and "SIGTERM" in err
    done = len(list(outdir.glob("cache/mc/*/trial_*.parquet")))
    assert 3 <= done < 10
    assert not list(outdir.glob("cache/mc/*/*.tmp")), "a half-written trial file was left behind"
    (run,) = all_runs(client())
    assert run.info.status == "KILLED"

    again = run_trn(*MC, output_dir=outdir)
    assert again.returncode == 0, again.stderr[-3000:]
    assert f"{10 - done} run now" in again.stdout and f"{done} reused" in again.stdout
    resumed = _latest_metrics(outdir)

    shutil.rmtree(outdir / "cache" / "mc")
    fresh = run_trn(*MC, output_dir=outdir)
    assert fresh.returncode == 0 and "10 run now" in fresh.stdout
    uninterrupted = _latest_metrics(outdir)
    assert {k: v for k, v in resumed.items() if k not in VOLATILE} == {
        k: v for k, v in uninterrupted.items() if k not in VOLATILE
    }


@pytest.mark.slow  # 30 s: nine cases; `make test-full`
def test_fault_matrix_writes_its_table_and_stays_bounded_without_a_bias(tmp_path, outdir):
    p = run_trn("+experiment=fault_matrix", "world=synthetic_tiny", "task.n_trials=3", "task.frames=120",
                f"task.publish_dir={tmp_path / 'fm'}", "task.publish=true", "task.progress=false",
                output_dir=outdir)  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    import pandas as pd

    table = pd.read_csv(tmp_path / "fm" / "table.csv")
    assert set(table["case"]) >= {"baseline", "false_alarms_50", "misses_50", "blackout_20_frames", "bias_2px"}
    unbiased = table[table["case"] != "bias_2px"]
    assert unbiased["bounded"].all(), unbiased[["case", "vs_baseline"]]
    # A constant 2 px bias is indistinguishable from a 2 px position offset: it shows up as ~2 x 390 m.
    bias = table[table["case"] == "bias_2px"].iloc[0]
    assert 500 < bias["final_pos_mean_m"] < 1100


@pytest.mark.slow  # 30 s: three short trainings; `make test-full`
def test_training_resumes_from_the_last_checkpoint(outdir):
    args = ["+experiment=train_detector", "world=synthetic_tiny", "data.datasets.train.n=12", "task.batch_size=4",
            "+trainer.limit_train_batches=2", "+trainer.limit_val_batches=1", "logger=none"]  # fmt: skip
    first = run_trn(*args, "trainer.max_epochs=1", output_dir=outdir)  # as if stopped after one epoch
    assert first.returncode == 0, first.stderr[-3000:]
    (run_dir,) = outdir.glob("runs/*/*train_detector")
    assert (run_dir / "checkpoints" / "last.ckpt").is_file()
    second = run_trn(*args, "trainer.max_epochs=2", f"task.resume_from={run_dir}", output_dir=outdir)
    assert second.returncode == 0, second.stderr[-3000:]
    assert "Restored all states from the checkpoint" in second.stdout + second.stderr
    metrics = json.loads(sorted(outdir.glob("runs/*/*train_detector/metrics.json"))[-1].read_text())
    assert metrics["epochs"] == 2.0
    missing = run_trn(*args, f"task.resume_from={outdir / 'nowhere'}", output_dir=outdir)
    assert missing.returncode != 0 and "task.resume_from=" in missing.stderr and "nowhere" in missing.stderr


def _blas_threads_in_child():
    import os

    import numpy  # noqa: F401 -- imported as a worker imports it

    return {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")}


def test_spawned_workers_run_one_blas_thread_and_the_parent_keeps_its_own(monkeypatch):
    from concurrent.futures import ProcessPoolExecutor

    from trn.sim.montecarlo import one_thread_per_worker, spawn_context

    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")  # a user's own choice is kept
    with ProcessPoolExecutor(1, mp_context=spawn_context()) as pool:
        with one_thread_per_worker():
            future = pool.submit(_blas_threads_in_child)
        assert future.result() == {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "3"}
    import os

    assert "OPENBLAS_NUM_THREADS" not in os.environ and os.environ["OMP_NUM_THREADS"] == "3"

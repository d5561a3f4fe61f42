"""Multiruns: one parent MLflow run, one nested child per job, jobs in one sweep folder."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import all_runs, run_trn


@pytest.mark.slow  # 37 s on 2 cores: the default suite stays under 10 min; `make test-slow`
def test_joblib_multirun_makes_parent_and_two_children(outdir: Path, client):
    proc = run_trn(
        "-m", "task=info", "hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "+seed=1,2", output_dir=outdir
    )
    assert proc.returncode == 0, proc.stderr

    runs = all_runs(client())
    parents = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    children = [r for r in runs if "mlflow.parentRunId" in r.data.tags]
    assert len(parents) == 1 and len(children) == 2
    (parent,) = parents
    assert parent.info.status == "FINISHED" and parent.data.metrics["n_jobs"] == 2
    assert {c.data.tags["mlflow.parentRunId"] for c in children} == {parent.info.run_id}
    assert sorted(c.data.params["seed"] for c in children) == ["1", "2"]
    assert all(c.info.status == "FINISHED" for c in children)

    # Both jobs share the sweep folder the parent recorded, one numbered subfolder each.
    sweep_dir = Path(parent.data.tags["trn.sweep_dir"])
    assert sweep_dir.is_relative_to(outdir / "multiruns")
    assert sorted(Path(c.data.tags["trn.output_dir"]) for c in children) == [sweep_dir / "0", sweep_dir / "1"]


def test_sweep_with_a_failing_job_marks_parent_failed(outdir: Path, client):
    proc = run_trn("-m", "task=info", "task.require=[json],[no_such_module_xyz]", output_dir=outdir)
    assert proc.returncode != 0
    assert "no_such_module_xyz" in proc.stderr

    runs = all_runs(client())
    by_status = sorted(
        (("parent" if "mlflow.parentRunId" not in r.data.tags else "child"), r.info.status) for r in runs
    )
    assert by_status == [("child", "FAILED"), ("child", "FINISHED"), ("parent", "FAILED")]


def test_runs_started_in_the_same_second_get_their_own_folders(outdir: Path):
    import subprocess
    import sys

    from tests.conftest import REPO, trn_env

    procs = [
        subprocess.Popen(
            [sys.executable, "-m", "trn.run", "task=info", "logger=none"],
            cwd=REPO,
            env=trn_env(outdir),
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
        )
        for _ in range(3)
    ]
    assert all(p.wait(timeout=300) == 0 for p in procs)
    assert len(list(outdir.glob("runs/*/*/metrics.json"))) == 3


@pytest.mark.slow  # 20 s; the joblib sweeps stay in the default suite
def test_submitit_local_launcher_runs_a_two_job_sweep(outdir: Path, client):
    # The SLURM code path (submitit), run locally: each job in its own submitit process.
    proc = run_trn("-m", "task=info", "hydra/launcher=submitit_local", "hydra.launcher.timeout_min=5", "+seed=1,2",
                   output_dir=outdir, timeout=300)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    runs = all_runs(client())
    children = [r for r in runs if "mlflow.parentRunId" in r.data.tags]
    assert len(children) == 2 and all(c.info.status == "FINISHED" for c in children)
    assert sorted(c.data.params["seed"] for c in children) == ["1", "2"]
    assert all(c.data.tags["trn.launcher"] == "submitit_local" for c in runs if "mlflow.parentRunId" not in c.data.tags)


TINY_MC = ["+experiment=mc_5km", "measurement=simulated", "world=synthetic_tiny", "task.publish_dir=null",
           "task.progress=false"]  # fmt: skip


@pytest.mark.slow  # a 4-job sweep of process pools; `make test-full`
def test_joblib_sweep_of_the_monte_carlo_runs_its_process_pools(outdir: Path, client):
    # The README's first sweep, tiny: 4 jobs on 2 loky workers (each reused once), each job starting its own
    # pool of 2 spawned processes for its trials.
    proc = run_trn("-m", *TINY_MC, "task.n_trials=2", "task.n_jobs=2", "task.frames=30", "hydra/launcher=joblib",
                   "hydra.launcher.n_jobs=2", "matcher=hungarian,quadrant", "filter.r_scale=1,2", output_dir=outdir,
                   timeout=900)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "cannot find context" not in proc.stderr
    runs = all_runs(client())
    parents = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    children = [r for r in runs if "mlflow.parentRunId" in r.data.tags]
    assert len(parents) == 1 and parents[0].info.status == "FINISHED"
    assert len(children) == 4 and all(c.info.status == "FINISHED" for c in children)
    assert {c.data.tags["mlflow.parentRunId"] for c in children} == {parents[0].info.run_id}
    assert all(c.data.metrics["trials_run"] == 2 and c.data.metrics["trials"] == 2 for c in children)


@pytest.mark.slow  # 19 s: a sweep killed mid-run; `make test-full`
def test_sigterm_of_a_running_joblib_sweep_marks_its_parent_killed(outdir: Path, client):
    import signal
    import subprocess
    import sys
    import time

    from tests.conftest import REPO, trn_env

    args = [*TINY_MC, "task.n_trials=40", "task.n_jobs=1", "task.frames=150", "hydra/launcher=joblib",
            "hydra.launcher.n_jobs=2", "filter.r_scale=1,2"]  # fmt: skip
    proc = subprocess.Popen([sys.executable, "-m", "trn.run", "-m", *args], cwd=REPO, env=trn_env(outdir),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)  # fmt: skip
    deadline = time.monotonic() + 240
    while time.monotonic() < deadline and not list(outdir.glob("cache/mc/*/trial_*.parquet")):
        assert proc.poll() is None, proc.communicate()[1][-3000:]
        time.sleep(0.2)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode != 0, err[-3000:]
    runs = all_runs(client())
    (parent,) = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    children = [r for r in runs if "mlflow.parentRunId" in r.data.tags]
    assert parent.info.status == "KILLED"
    assert children and all(c.info.status == "KILLED" for c in children)

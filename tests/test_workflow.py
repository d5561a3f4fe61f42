"""The daily workflow: a sweep compared by `task=compare` and in the MLflow server, reports written from the
store, notebooks executed against runs made here, every experiment smoke-tested."""

from __future__ import annotations

import pandas as pd
import pytest

from tests.conftest import REPO, all_runs, mlflow_server, run_trn, sqlite_uri

TINY_MC = ["+experiment=mc_5km", "measurement=simulated", "world=synthetic_tiny", "task.n_trials=2",
           "task.frames=30", "task.n_jobs=1", "task.progress=false"]  # fmt: skip


@pytest.fixture(scope="module")
def sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("workflow") / "outputs"
    # The sweep, tiny, with the experiment's publish_dir kept (here a temporary one): none may write it.
    pub = out.parent / "experiments" / "mc_5km"
    p = run_trn("-m", *TINY_MC, f"task.publish_dir={pub}", "matcher=hungarian,quadrant", "filter.r_scale=1,2",
                output_dir=out, timeout=600)  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    return out


def test_a_sweep_publishes_nothing_and_its_jobs_say_why(sweep):
    from mlflow.tracking import MlflowClient

    assert not (sweep.parent / "experiments").exists()
    logs = list((sweep / "multiruns").glob("*/*/*/*.log"))
    why = "multirun sweep, not the experiment's canonical run; pass task.publish=true to publish"
    assert len(logs) == 4 and all(why in f.read_text() for f in logs), logs
    runs = all_runs(MlflowClient(tracking_uri=sqlite_uri(sweep)))
    assert not [r for r in runs if r.data.tags.get("trn.published")]  # make report finds none of them


@pytest.mark.slow  # 49 s with a real mlflow server; `make test-slow` (CI runs it)
def test_a_2x2_sweep_compares_with_its_overrides_and_shows_in_the_server(sweep, tmp_path):
    from mlflow.tracking import MlflowClient

    csv = tmp_path / "compare.csv"
    p = run_trn("task=compare", "logger=none", f"task.output={csv}", output_dir=sweep)
    assert p.returncode == 0, p.stderr[-3000:]
    table = pd.read_csv(csv)
    assert len(table) == 4 and (table["status"] == "FINISHED").all()
    pairs = set(zip(table["matcher"], table["filter.r_scale"].astype(float), strict=True))
    assert pairs == {("hungarian", 1.0), ("hungarian", 2.0), ("quadrant", 1.0), ("quadrant", 2.0)}
    assert table["final_pos_mean_m"].notna().all() and "quadrant" in p.stdout
    # The terminal gets the varying overrides and the short headline set; the CSV keeps every metric.
    header = next(line for line in p.stdout.splitlines() if line.lstrip().startswith("job"))
    assert header.split() == ["job", "filter.r_scale", "matcher", "status", "final_pos_mean_m", "steady_pos_mean_m",
                              "steady_vel_mean_mps", "pcrb_steady_pos_m", "converged_fraction",
                              "nees_in_band_fraction", "matches_per_frame"]  # fmt: skip
    assert {"final_horiz_mean_m", "steady_nees_mean", "trials_run"} <= set(table.columns)
    p = run_trn("task=compare", "logger=none", "compare.metrics=[final_horiz_mean_m]", f"task.output={csv}",
                output_dir=sweep)  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    header = next(line for line in p.stdout.splitlines() if line.lstrip().startswith("job"))
    assert header.split()[-2:] == ["status", "final_horiz_mean_m"]

    runs = all_runs(MlflowClient(tracking_uri=sqlite_uri(sweep)))
    (parent,) = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    # MLflow 3's UI shows a model-training experiment's runs, not its GenAI trace pages.
    exp = MlflowClient(tracking_uri=sqlite_uri(sweep)).get_experiment(parent.info.experiment_id)
    assert exp.tags["mlflow.experimentKind"] == "custom_model_development"
    import requests

    with mlflow_server(sqlite_uri(sweep), tmp_path / "server.log") as base:
        exp = requests.get(f"{base}/api/2.0/mlflow/experiments/get-by-name", params={"experiment_name": "mc_5km"},
                           timeout=30).json()["experiment"]  # fmt: skip
        query = {"experiment_ids": [exp["experiment_id"]], "max_results": 100}
        found = requests.post(f"{base}/api/2.0/mlflow/runs/search", json=query, timeout=30).json()
    ids = {r["info"]["run_id"]: {t["key"]: t["value"] for t in r["data"].get("tags", [])} for r in found["runs"]}
    assert parent.info.run_id in ids
    kids = [k for k, tags in ids.items() if tags.get("mlflow.parentRunId") == parent.info.run_id]
    assert len(kids) == 4


@pytest.mark.slow  # 55 s: a Monte Carlo, then make report; `make test-slow` (CI runs it)
def test_report_cites_the_metric_of_the_run_it_names(tmp_path, outdir):
    pub = tmp_path / "experiments"
    p = run_trn(*TINY_MC, f"task.publish_dir={pub / 'mc_5km'}", "task.publish=true", output_dir=outdir)
    assert p.returncode == 0, p.stderr[-3000:]
    p = run_trn("task=report", "logger=none", f"task.experiments_dir={pub}", output_dir=outdir)
    assert p.returncode == 0, p.stderr[-3000:]
    text = (pub / "mc_5km" / "README.md").read_text()
    from mlflow.tracking import MlflowClient

    (run,) = [r for r in all_runs(MlflowClient(tracking_uri=sqlite_uri(outdir))) if r.info.status == "FINISHED"]
    assert run.info.run_id in text
    final = f"{run.data.metrics['final_pos_mean_m']:.1f}"
    assert f"| final 3D position error (m, mean) | {final} | a few hundred m |" in text
    assert "![errors.png](errors.png)" in text
    assert "No published run" in (pub / "mc_1km_500" / "README.md").read_text()  # nothing made: says so


@pytest.mark.slow  # 49 s: both notebooks executed; `make test-slow` (CI runs it)
def test_notebooks_execute_against_runs_made_here(sweep, tmp_path, monkeypatch):
    import nbformat
    from nbclient import NotebookClient

    out = sweep
    p = run_trn("+experiment=characterize_6500", "world=synthetic_tiny", "detector=simulated",
                "data.datasets.characterization.n=20", "characterize.publish_dir=null", output_dir=out)  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    monkeypatch.setenv("TRN_TRACKING_URI", sqlite_uri(out))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    import re

    from mlflow.tracking import MlflowClient

    printed = {}
    for name in ("monte_carlo_envelopes.ipynb", "characterization.ipynb"):
        nb = nbformat.read(REPO / "notebooks" / name, as_version=4)
        NotebookClient(
            nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
        ).execute()
        printed[name] = "".join(o.get("text", "") for c in nb.cells for o in c.get("outputs", []))
    # The Monte Carlo notebook names a run of this store and prints that run's own numbers.
    client = MlflowClient(tracking_uri=sqlite_uri(out))
    run_id = re.search(r"run (\w+): (\d+) trials x (\d+) frames", printed["monte_carlo_envelopes.ipynb"])
    assert run_id, printed["monte_carlo_envelopes.ipynb"]
    m = client.get_run(run_id.group(1)).data.metrics
    assert (int(run_id.group(2)), int(run_id.group(3))) == (int(m["trials"]), int(m["frames"])) == (2, 30)
    assert f"final 3D error {m['final_pos_mean_m']:.1f} m (mean)" in printed["monte_carlo_envelopes.ipynb"]
    # The characterization notebook shows the summary of the 20-image run made above.
    assert re.search(r"^\s*images\s+20(\.0+)?\s", printed["characterization.ipynb"], re.M), printed[
        "characterization.ipynb"
    ]


@pytest.mark.slow
@pytest.mark.smoke  # the real-image experiments run whole on nac_dev here (tens of minutes): not in CI's test-slow
def test_smoke_runs_every_experiment(tmp_path):
    import subprocess
    import sys

    p = subprocess.run([sys.executable, "-m", "trn.workflow.smoke", "--output-dir", str(tmp_path / "smoke")],
                       cwd=REPO, capture_output=True, text=True, timeout=1200)  # fmt: skip
    assert p.returncode == 0, p.stdout[-3000:]
    experiments = sorted(f.stem for f in (REPO / "conf" / "experiment").glob("*.yaml"))
    assert f"{len(experiments)}/{len(experiments)} experiments ran" in p.stdout


@pytest.mark.slow  # 38 s on 2 cores: the default suite stays under 10 min; `make test-slow`
def test_optuna_search_minimises_the_objective_with_a_child_run_per_trial(outdir, client):
    p = run_trn("-m", *TINY_MC, "task.publish_dir=null", "+hparams_search=mc_filter_optuna",
                "hydra.sweeper.n_trials=2", output_dir=outdir, timeout=600)  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    assert "Best parameters" in p.stdout + p.stderr
    runs = all_runs(client())
    children = [r for r in runs if "mlflow.parentRunId" in r.data.tags]
    assert len(children) == 2 and all("steady_pos_mean_m" in c.data.metrics for c in children)
    assert {c.data.params["filter.r_scale"] for c in children} != {"1.0"}  # the sampler moved it


@pytest.mark.slow
def test_the_mlflow_ui_shows_the_sweep_in_headless_chromium(sweep, tmp_path):
    import re
    import shutil
    import subprocess

    from mlflow.tracking import MlflowClient

    browser = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if browser is None:
        pytest.skip("no Chromium on this machine (apt install chromium)")
    client = MlflowClient(tracking_uri=sqlite_uri(sweep))
    exp = client.get_experiment_by_name("mc_5km")
    runs = client.search_runs([exp.experiment_id], max_results=100)
    (parent,) = [r for r in runs if "mlflow.parentRunId" not in r.data.tags]
    # `make ui`'s command: mlflow server on the project store, bound to 127.0.0.1
    with mlflow_server(sqlite_uri(sweep), tmp_path / "server.log") as base:
        dom = subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=30000",
                              "--dump-dom", f"{base}/#/experiments/{exp.experiment_id}/runs"],
                             capture_output=True, text=True, timeout=180).stdout  # fmt: skip
    text = re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", re.sub(r"<style.*?</style>", " ", dom, flags=re.S)))
    assert parent.info.run_name in text, text[-2000:]
    assert f"{len(runs)} matching runs" in text  # the parent and its 4 children


@pytest.mark.slow  # 66 s on 2 cores: the default suite stays under 10 min; `make test-slow`
def test_eval_detector_scores_the_listed_catalog_and_every_drawn_crater(tmp_path):
    """With the world's listing rule the band is scored on the listed catalog and, beside it, on every crater
    the world drew (the same images); with no rule the second score is absent."""
    import json

    out = tmp_path / "outputs"
    args = ["+experiment=eval_detector", "world=synthetic_tiny", "detector=simulated", "task.baseline=null",
            "data.datasets.test.n=12", "task.min_diameter_px=2", "task.publish=false"]  # fmt: skip
    p = run_trn(*args, output_dir=out, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "every drawn crater" in p.stdout
    (metrics,) = [json.loads(f.read_text()) for f in out.glob("runs/*/*/metrics.json")]
    listed, drawn = metrics["simulated_catalog_in_frame_truth"], metrics["simulated_drawn_in_frame_truth"]
    assert 0 < listed <= drawn  # the listed craters are some of the drawn ones
    assert metrics["simulated_drawn_in_frame_recall"] <= metrics["simulated_catalog_in_frame_recall"] + 1e-9
    p = run_trn(*args, "world.listing.max_rim_erased=null", output_dir=tmp_path / "every", timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    (metrics,) = [json.loads(f.read_text()) for f in (tmp_path / "every").glob("runs/*/*/metrics.json")]
    assert "simulated_drawn_in_frame_recall" not in metrics and metrics["simulated_catalog_in_frame_truth"] >= listed


def test_eval_detector_scores_other_detectors_beside_on_the_sensed_world(tmp_path):
    """`task.also` scores more detectors on the same images, each under its own name; the band rendered
    through the sensor (map=world_sensed) labels its craters as the shaded mosaic does."""
    import json

    out = tmp_path / "outputs"
    exact = "+task.also.exact={_target_: trn.detect.detectors.SimulatedDetector, sigma_px: 0.0}"
    # false alarms at score 0.5, true detections at 1: the threshold sweep above 0.5 drops every random one
    p = run_trn("+experiment=eval_detector", "world=synthetic_tiny", "map=world_sensed", "detector=simulated",
                "detector.sigma_px=1.5", "detector.false_alarm_rate=0.5", "task.baseline=null",
                "data.datasets.test.n=8", "task.min_diameter_px=2", "task.publish=false", "task.thresholds=[0.75,0.3]",
                exact, output_dir=out, timeout=600)  # fmt: skip
    assert p.returncode == 0, p.stderr[-3000:]
    (metrics,) = [json.loads(f.read_text()) for f in out.glob("runs/*/*/metrics.json")]
    low, high = "simulated_at0.30_catalog_in_frame_", "simulated_at0.75_catalog_in_frame_"
    assert metrics[low + "f1"] == metrics["simulated_catalog_in_frame_f1"]  # every detection scores >= 0.3
    # left: the true detections 1.5 px per axis put beyond the 2 px rule
    assert metrics["simulated_catalog_in_frame_precision"] + 0.1 < metrics[high + "precision"]
    assert metrics[high + "recall"] == metrics[low + "recall"]  # no true detection lost
    assert "at higher centre thresholds" in p.stdout and list(out.glob("runs/*/*/thresholds.csv"))
    assert metrics["exact_truth"] == metrics["simulated_truth"] > 0  # the same images, the same scored craters
    assert "no crater relief in the labels" not in p.stderr  # the sensed map's DEM measured the relief
    assert metrics["exact_recall"] == 1.0 and metrics["exact_radial_mean_px"] < 1e-6
    assert metrics["simulated_recall"] < 1.0  # 1.5 px per axis: many fall outside the 2 px rule
    # the misses' anatomy (trn.eval.anatomy) counts the same craters; the displaced ones are found off-centre
    assert metrics["simulated_anatomy_craters"] == metrics["simulated_catalog_in_frame_truth"]
    assert metrics["exact_anatomy_misses"] == 0 and metrics["simulated_anatomy_misses"] > 0
    assert metrics["simulated_anatomy_misses_off_centre_fraction"] > 0.5
    assert list(out.glob("runs/*/*/misses.csv")) and "of them nested in a larger one" in p.stdout
    p = run_trn(
        "+experiment=eval_detector",
        "world=synthetic_tiny",
        "detector=simulated",
        "task.baseline=null",
        "+task.also.simulated={_target_: trn.detect.detectors.SimulatedDetector}",
        output_dir=out,
        timeout=600,
    )
    assert p.returncode != 0 and "task.also.simulated: the name is taken" in p.stderr

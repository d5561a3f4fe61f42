"""The global sensor characterization on a tiny world: exact with a perfect detector, recovers an injected
sigma, and gives identical numbers sharded or not (and resumes from the chunks already done)."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from omegaconf import OmegaConf

from tests.conftest import run_trn
from trn.config import _calibrated, register_resolvers

TINY = ["+experiment=characterize_6500", "world=synthetic_tiny", "detector=simulated",
        "data.datasets.characterization.n=80", "characterize.chunk_size=20",
        "characterize.publish_dir=null"]  # fmt: skip


def _metrics(outdir, name="characterize_6500"):
    paths = sorted(outdir.glob(f"runs/*/*{name}/metrics.json"), key=lambda p: p.stat().st_mtime)
    return json.loads(paths[-1].read_text())


@pytest.fixture(scope="module")
def tiny_out(tmp_path_factory):
    return tmp_path_factory.mktemp("characterize") / "outputs"


@pytest.mark.slow  # 54 s: two characterization runs; `make test-slow` (CI runs it)
def test_perfect_detector_has_zero_error_and_noise_is_recovered(tiny_out):
    p = run_trn(*TINY, "detector.sigma_px=0.0", output_dir=tiny_out)
    assert p.returncode == 0, p.stderr[-3000:]
    m = _metrics(tiny_out)
    assert m["matches"] > 200 and m["recall"] == 1.0 and m["false_alarms"] == 0
    assert m["radial_mean_px"] == 0.0 and m["sigma_px"] == 0.0
    # The summary table puts this run's numbers beside the paper's, row by row.
    run_dir = sorted(tiny_out.glob("runs/*/*characterize_6500"))[-1]
    table = pd.read_csv(run_dir / "summary.csv").set_index("quantity")
    matches = table.loc["matches (craters >= min size, within tau)"]
    assert float(matches["trn"]) == m["matches"] and float(matches["paper"]) == 80293
    assert float(table.loc["std of radial error (px)", "paper"]) == 0.4285
    printed = p.stdout.replace(",", "")  # the paper column mixes numbers and blanks: printed without separators
    assert f"{m['matches']:.0f}" in printed and "80293" in printed
    p = run_trn(*TINY, "detector.sigma_px=0.5", output_dir=tiny_out)
    assert p.returncode == 0, p.stderr[-3000:]
    m = _metrics(tiny_out)
    n = m["matches"]
    assert abs(m["sigma_px"] - 0.5) < 4 * 0.5 / (2 * 2 * n) ** 0.5  # sampling error of a sigma from 2n samples
    assert abs(m["dx_mean_px"]) < 4 * 0.5 / n**0.5 and abs(m["dy_mean_px"]) < 4 * 0.5 / n**0.5
    run_dir = sorted(tiny_out.glob("runs/*/*characterize_6500"))[-1]
    assert json.loads((run_dir / "sigma.json").read_text())["sigma_px"] == pytest.approx(m["sigma_px"])
    assert (run_dir / "errors.png").stat().st_size > 10_000


@pytest.mark.slow  # 46 s: four sharded runs; `make test-slow` (CI runs it)
def test_sharded_runs_equal_a_single_process_and_resume(tiny_out):
    args = [*TINY, "detector.sigma_px=0.3"]
    p = run_trn(*args, output_dir=tiny_out)
    assert p.returncode == 0, p.stderr[-3000:]
    single = _metrics(tiny_out)
    shutil.rmtree(tiny_out / "cache" / "characterize")  # forget the chunks: the shards recompute them
    p0 = run_trn(*args, "characterize.shard=0", "characterize.num_shards=2", output_dir=tiny_out)
    assert p0.returncode == 0, p0.stderr[-3000:]
    assert "Run the other shards" in p0.stdout
    p1 = run_trn(*args, "characterize.shard=1", "characterize.num_shards=2", output_dir=tiny_out)
    assert p1.returncode == 0, p1.stderr[-3000:]
    sharded = _metrics(tiny_out)
    keys = ["matches", "truth", "detections", "radial_mean_px", "radial_std_px", "dx_mean_px", "dy_mean_px", "sigma_px"]
    assert {k: sharded[k] for k in keys} == {k: single[k] for k in keys}
    p = run_trn(*args, output_dir=tiny_out)  # everything cached: a merge only
    assert p.returncode == 0 and "(4 already done)" in p.stdout + p.stderr


def test_bad_shard_is_refused_by_name(tiny_out):
    p = run_trn(*TINY, "characterize.shard=2", "characterize.num_shards=2", output_dir=tiny_out)
    assert p.returncode != 0 and "characterize.shard=2" in p.stderr


def test_calibrated_sigma_resolver(tmp_path):
    register_resolvers()
    f = tmp_path / "sigma.json"
    cfg = OmegaConf.create({"s": f"${{trn.calibrated:{f},sigma_px,0.4285}}"})
    assert cfg.s == 0.4285  # not measured yet: the default
    f.write_text(json.dumps({"sigma_px": 0.61}))
    assert OmegaConf.create({"s": f"${{trn.calibrated:{f},sigma_px,0.4285}}"}).s == 0.61
    f.write_text(json.dumps({"radial_std_px": 0.4}))
    with pytest.raises(KeyError, match="sigma_px"):
        _calibrated(str(f), "sigma_px", 0.4285)


def test_held_out_selection_contains_no_image_that_shares_ground_with_a_training_image():
    from hydra.utils import instantiate

    from trn.eval.characterize import held_out
    from trn.geo.cameras import OrthoCamera, nadir_pose
    from trn.geo.frames import angular_distance

    datasets = OmegaConf.load(Path(__file__).parents[1] / "conf/data/paper.yaml").datasets  # the shipped samplers
    train, sweep = instantiate(datasets.train), instantiate(datasets.characterization)
    camera = OrthoCamera()
    r = lambda f: f[["x", "y", "z"]].to_numpy(float)  # noqa: E731
    footprint = max(camera.footprint_radius(nadir_pose(p))[1] for p in r(sweep)[:50])
    keep = held_out(sweep, train, footprint)
    assert 0.05 < keep.mean() < 0.25, f"{keep.mean():.0%} of the sweep held out"  # ~79% falls in the training band
    # Independently of the selection's angular rule: no ground point of a selected image is inside any
    # training image (a grid of each selected image's pixels projected into every nearby training camera).
    grid = camera.pixel_grid()[::15, ::15].reshape(-1, 2)
    train_r = r(train)
    for p in r(sweep)[keep]:
        ground, ok = camera.rays_to_surface(nadir_pose(p), grid)
        near = angular_distance(p, train_r) < 4 * footprint
        for q in train_r[near]:
            _, seen = camera.project(nadir_pose(q), ground[ok])
            assert not seen.any()


def test_the_wide_gate_keeps_the_tails_the_2px_gate_cuts_and_held_out_terrain_is_scored_beside(tiny_out):
    import math

    p = run_trn(*TINY, "detector.sigma_px=0.9", output_dir=tiny_out)
    assert p.returncode == 0, p.stderr[-3000:]
    m = _metrics(tiny_out)
    # Gaussian per-axis sigma 0.9: P(radial > 2 px) = exp(-2^2 / (2 sigma^2)); the 5 px gate keeps them
    expected = math.exp(-4 / (2 * 0.81))
    assert m["beyond_tau_fraction"] == pytest.approx(expected, abs=4 * (expected / m["ungated_matches"]) ** 0.5)
    assert m["sigma_robust_px"] == pytest.approx(0.9, rel=0.1)
    assert m["sigma_px"] < 0.85  # the 2 px gate cuts the tails: optimistic
    assert m["ungated_matches"] > m["matches"]
    assert 0 < m["held_out_images"] < m["images"] and m["held_out_sigma_robust_px"] == pytest.approx(0.9, rel=0.2)
    sigma = json.loads((sorted(tiny_out.glob("runs/*/*characterize_6500"))[-1] / "sigma.json").read_text())
    assert sigma["sigma_robust_px"] == pytest.approx(m["sigma_robust_px"])
    assert sigma["beyond_2px_fraction"] == pytest.approx(m["beyond_tau_fraction"])

"""The centre-lean probe (trn.eval.lean) on constructed pairs: a lean that turns with the sun and differs by
size is recovered and removed on held-out images; a lean-free detector gains nothing."""

import numpy as np
import pandas as pd
import pytest

from trn.eval.lean import apply_lean, centre_stats, cross_validated, fit_lean, matched_offsets, offsets_from_run


def _pairs(lean_px: float, seed: int = 0, n: int = 4000) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    sun = rng.choice([30.0, 120.0, 210.0, 300.0], n)
    r = rng.uniform(5, 40, n)
    az = np.radians(sun)
    sign = np.where(r < 10, -1.0, 1.0)  # small and large craters lean apart, as the heat peaks and rim circles do
    dx = lean_px * sign * np.sin(az) + rng.normal(0, 0.3, n)
    dy = 0.5 * lean_px * np.cos(az) + rng.normal(0, 0.3, n)
    return pd.DataFrame({"frame": rng.integers(0, 100, n), "sun_azimuth_deg": sun, "r": r, "dx": dx, "dy": dy})


def test_a_lean_that_turns_with_the_sun_is_fitted_and_removed_on_held_out_images():
    table = _pairs(0.3)
    coef = fit_lean(table)
    small = coef[0]  # r < 6 px: dx on sin(az) is -0.3, dy on cos(az) is +0.15
    assert small[1, 0] == pytest.approx(-0.3, abs=0.05) and small[2, 1] == pytest.approx(0.15, abs=0.05)
    corrected = centre_stats(apply_lean(table, coef))
    assert abs(corrected["dx_mean_px"]) < 0.02
    cv = cross_validated(table)
    assert len(cv) == 8  # two folds x four suns
    assert (cv["radial_mean_px_after"] < cv["radial_mean_px_before"] - 0.02).all()
    assert (cv["dx_mean_px_after"].abs() < cv["dx_mean_px_before"].abs()).all()


def test_no_lean_no_gain():
    cv = cross_validated(_pairs(0.0, seed=1))
    assert (cv["radial_mean_px_after"] - cv["radial_mean_px_before"]).abs().max() < 0.01


def test_pairs_keep_only_framed_craters_of_the_scored_size():
    truth = pd.DataFrame({"x": [50.0, 3.0, 100.0], "y": [50.0, 50.0, 100.0], "a": [10.0, 10.0, 3.0]})
    det = truth.assign(x=truth["x"] + 0.5)
    pairs = matched_offsets(det, truth, (256, 256))
    assert len(pairs) == 1 and pairs["dx"].iloc[0] == pytest.approx(0.5)  # rim out of frame; 6 px across: left out


def test_a_folder_that_is_no_run_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="config.yaml"):
        offsets_from_run(tmp_path)


def test_the_figure_draws_a_line_per_sun(tmp_path):
    from trn.eval.lean import lean_figure

    fig = lean_figure(_pairs(0.3))
    assert [len(ax.get_lines()) for ax in fig.axes] == [5, 5]  # four suns and the zero line, in x and in y
    fig.savefig(tmp_path / "lean.png")
    assert (tmp_path / "lean.png").stat().st_size > 0


def _calibration(tmp_path, lean_px: float = 0.3):
    from trn.eval.lean import LeanCalibration, detector_identity

    checkpoint = tmp_path / "detector.ckpt"
    checkpoint.write_bytes(b"weights")
    det_cfg = {"checkpoint": str(checkpoint), "tta": "rot180", "extraction": {"rim_refine_min_px": 8.0}}
    return LeanCalibration.from_pairs(_pairs(lean_px), 15.0, detector_identity(det_cfg)), det_cfg


def test_a_saved_calibration_corrects_detections_at_its_sun_and_refuses_another_detector_or_elevation(tmp_path):
    from trn.eval.lean import load_lean

    cal, det_cfg = _calibration(tmp_path)
    assert cal.sun_azimuths_deg == (30.0, 120.0, 210.0, 300.0)
    path = cal.save(tmp_path / "lean.json")
    back = load_lean(path)
    assert back.detector == cal.detector and back.sun_elevation_deg == 15.0
    np.testing.assert_allclose(back.lean, cal.lean, atol=1e-5)
    # under the sun at 120 deg a small crater leans dx = -0.3 sin(120) = -0.26, dy = 0.15 cos(120) = -0.075
    det = {"x": np.array([100.0, 50.0]), "y": np.array([80.0, 60.0]), "a": np.array([5.0, 25.0]), "score": [1, 1]}
    out = back.correct(det, 120.0)
    assert out["x"][0] == pytest.approx(100.26, abs=0.04) and out["y"][0] == pytest.approx(80.075, abs=0.04)
    assert out["x"][1] == pytest.approx(49.74, abs=0.06)  # a large one leans the other way
    assert out["score"] == det["score"] and det["x"][0] == 100.0  # the rest kept; the input left alone
    empty = {"x": np.zeros(0), "y": np.zeros(0), "a": np.zeros(0)}
    assert len(back.correct(empty, 90.0)["x"]) == 0
    back.check(path, dict(cal.detector))
    assert back.holds_at(16.0) and not back.holds_at(30.0)  # within the elevation tolerance, and not
    other = {**cal.detector, "tta": "none"}
    with pytest.raises(ValueError, match=r"lean.json: measured on another detector \(differs in \['tta'\]\)"):
        back.check(path, other)
    from trn.eval.lean import detector_identity

    assert detector_identity({**det_cfg, "precision": "fp32"}) == cal.detector  # float32: as measured
    with pytest.raises(ValueError, match=r"differs in \['precision'\]"):  # its bf16 copy's peaks move a little
        back.check(path, detector_identity({**det_cfg, "precision": "bf16"}))


def test_the_lean_is_interpolated_between_the_measured_suns_all_round_and_sparse_cells_are_left_alone():
    from trn.eval.lean import LeanCalibration

    lean = np.zeros((2, 3, 2))
    lean[0, :, 0] = [0.3, -0.3, 0.0]  # radius bin 0 (< 6 px), x lean at the suns 0, 90 and 270 deg
    counts = np.array([[50, 50, 50], [50, 5, 50]])
    cal = LeanCalibration(lean, counts, (0.0, 6.0, np.inf), (0.0, 90.0, 270.0), 15.0, {}, min_pairs=20)
    r = np.full(5, 4.0)
    x = cal.lean_at(r, np.array([0.0, 45.0, 90.0, 315.0, 360.0]))[:, 0]
    np.testing.assert_allclose(x, [0.3, 0.0, -0.3, 0.15, 0.3])  # 315: halfway from 270 (0.0) round to 360 (0.3)
    lean[1, 1] = [9.0, 9.0]  # a cell of 5 pairs: not corrected
    assert (cal.lean_at(np.array([10.0]), 90.0) == 0.0).all()


def test_a_missing_or_foreign_calibration_file_is_named(tmp_path):
    from trn.eval.lean import load_lean

    with pytest.raises(FileNotFoundError, match="nope.json: no such file"):
        load_lean(tmp_path / "nope.json")
    (tmp_path / "other.json").write_text('{"kind": "something else"}')
    with pytest.raises(ValueError, match="other.json: not a detector lean calibration"):
        load_lean(tmp_path / "other.json")
    (tmp_path / "broken.json").write_text("{not json")
    with pytest.raises(ValueError, match="broken.json: not a detector lean calibration"):
        load_lean(tmp_path / "broken.json")


def test_the_monte_carlo_corrects_at_its_maps_sun_and_flies_without_it_where_it_does_not_hold(tmp_path, caplog):
    from omegaconf import OmegaConf

    from trn.sim.setup import detector_key, lean_correction

    cal, det_cfg = _calibration(tmp_path)
    path = cal.save(tmp_path / "lean.json")
    sun = {"_target_": "trn.world.world_dem_sun", "sun_azimuth_deg": 120.0, "sun_elevation_deg": 15.0}
    cfg = OmegaConf.create({"detector": {**det_cfg, "batch_size": 4, "lean": str(path)},
                            "map": {"_target_": "trn.world.sensor.SensorMap", "source": sun}})  # fmt: skip
    correct = lean_correction(cfg)
    out = correct({"x": np.array([100.0]), "y": np.array([80.0]), "a": np.array([5.0])})
    assert out["x"][0] == pytest.approx(100.26, abs=0.04)  # the small crater's lean at 120 deg, as above
    # the lean is not part of the detections' cache key: the cached detections are corrected, not redetected
    assert "lean" not in detector_key(cfg.detector)
    assert lean_correction(OmegaConf.merge(cfg, {"detector": {"lean": None}})) is None
    # the WAC-like mosaic (no sun to correct at) and another sun elevation: flown without it, and said so
    flat = OmegaConf.merge(cfg, {"map": {"source": {"sun_azimuth_deg": None}}})
    assert lean_correction(flat) is None and "has no map.source.sun_azimuth_deg" in caplog.text
    high = OmegaConf.merge(cfg, {"map": {"source": {"sun_elevation_deg": 40.0}}})
    assert lean_correction(high) is None and "measured with the sun at 15 deg elevation, the map's is 40" in caplog.text
    with pytest.raises(ValueError, match="measured on another detector"):
        lean_correction(OmegaConf.merge(cfg, {"detector": {"extraction": {"rim_refine_min_px": 10.0}}}))


def test_a_saved_calibration_checked_on_other_pairs_removes_their_lean(tmp_path):
    from trn.eval.lean import calibration_check

    cal, _ = _calibration(tmp_path)
    result = calibration_check(_pairs(0.3, seed=2), cal)
    assert sorted(result["sun_azimuth_deg"]) == [30.0, 120.0, 210.0, 300.0]
    assert (result["dx_mean_px_after"].abs() < 0.03).all() and (result["dx_mean_px_before"].abs() > 0.05).any()
    assert (result["radial_mean_px_after"] < result["radial_mean_px_before"]).all()


def test_fit_lean_writes_a_calibration_the_monte_carlo_takes_and_refuses_a_map_without_a_sun(tmp_path):
    import json

    from tests.conftest import run_trn
    from trn.eval.lean import load_lean

    out, path = tmp_path / "outputs", tmp_path / "lean.json"
    args = ["+experiment=fit_lean", "world=synthetic_tiny", "map=world_sensed", "data.datasets.train.n=3",
            "task.sun_azimuths_deg=[30,150,270]", f"task.output={path}", "task.publish=false"]  # fmt: skip
    p = run_trn(*args, output_dir=out, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    lean = load_lean(path)
    assert lean.sun_azimuths_deg == (30.0, 150.0, 270.0) and lean.sun_elevation_deg == 15.0
    (metrics,) = [json.loads(f.read_text()) for f in out.glob("runs/*/*/metrics.json")]
    assert metrics["pairs"] > 0 and metrics["suns"] == 3 and "sun150_dx_mean_px_after" in metrics
    assert lean.detector["tta"] == "rot180" and lean.counts.sum() == metrics["pairs"]  # the default detector's pairs
    assert list(out.glob("runs/*/*/pairs.parquet"))
    p = run_trn("+experiment=fit_lean", "world=synthetic_tiny", "data.datasets.train.n=3", f"task.output={path}",
                output_dir=out, timeout=300)  # fmt: skip
    assert p.returncode != 0 and "has no map.source.sun_azimuth_deg" in p.stderr

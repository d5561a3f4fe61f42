"""A Monte Carlo's truths (trn.sim.truths, trn.sim.setup): dispersions and errors drawn as configured, each
truth with its own detections, trial i on truth i mod K."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trn.geo.cameras import OrthoCamera, PinholeCamera, nadir_pose
from trn.geo.constants import R_MOON
from trn.sim.truths import (
    ARCSEC,
    AttitudeError,
    CatalogError,
    Dispersions,
    IntrinsicsError,
    Spread,
    TruthModel,
    perturbed_attitudes,
    rng_for,
    small_rotation,
)

NOMINAL = {"_target_": "trn.nav.dynamics.truth_orbit", "n": 5, "altitude_km": 100.0, "inclination_deg": 85.0,
           "raan_deg": 165.0, "arg_lat0_deg": 0.0}  # fmt: skip


def test_dispersions_drawn_match_their_config():
    d = Dispersions(arg_lat0_deg=2.0, raan_deg=1.0, altitude_km=0.5, inclination_deg=0.25, velocity_mps=0.3)
    draws = [d.draw(NOMINAL, rng_for(0, 1, j)) for j in range(4000)]
    n = len(draws)
    for key, sigma in [("arg_lat0_deg", 2.0), ("raan_deg", 1.0), ("altitude_km", 0.5), ("inclination_deg", 0.25)]:
        v = np.array([s[key] for s in draws]) - NOMINAL[key]
        assert abs(v.mean()) < 4 * sigma / np.sqrt(n), key
        assert v.std() == pytest.approx(sigma, rel=0.05), key
    dv = np.array([s["delta_v_mps"] for s in draws])
    assert dv.std(axis=0) == pytest.approx([0.3] * 3, rel=0.06)
    assert draws[0]["n"] == 5 and draws[0]["_target_"] == NOMINAL["_target_"]
    with pytest.raises(ValueError, match="task.dispersions.raan_deg"):
        Dispersions(raan_deg=-1.0)


def test_the_spread_draws_uniform_starts_and_leaves_the_dispersions_draws_as_they_were():
    s = Spread(arg_lat0_deg=[-25.0, 25.0], raan_deg=(-10.0, 5.0))
    d = Dispersions(arg_lat0_deg=2.0, raan_deg=1.0)
    spread, fixed = TruthModel(d, s), TruthModel(d)
    truths = [spread.draw_truth(NOMINAL, 7, j) for j in range(3000)]
    plain = [fixed.draw_truth(NOMINAL, 7, j) for j in range(3000)]
    offsets = {
        k: np.array([t[k] - p[k] for t, p in zip(truths, plain, strict=True)]) for k in ("arg_lat0_deg", "raan_deg")
    }
    # the uniform offset is all that differs: the same Gaussian draw on top of it
    for key, (lo, hi) in (("arg_lat0_deg", (-25.0, 25.0)), ("raan_deg", (-10.0, 5.0))):
        v = offsets[key]
        assert lo <= v.min() < lo + 0.1 * (hi - lo) and hi - 0.1 * (hi - lo) < v.max() <= hi, key
        assert v.std() == pytest.approx((hi - lo) / np.sqrt(12), rel=0.05), key
    assert truths[3] == spread.draw_truth(NOMINAL, 7, 3)  # a pure function of (seed, j)
    # the planned arcs are drawn like the truths, from their own stream: the nominal first, none a truth
    arcs = spread.planning_arcs(NOMINAL, 7, 24)
    assert len(arcs) == 24 and arcs[0] == NOMINAL
    raans = {round(t["raan_deg"], 9) for t in truths}
    assert not any(round(a["raan_deg"], 9) in raans for a in arcs[1:])
    assert all(150.0 < a["raan_deg"] < 175.0 for a in arcs)
    nothing = TruthModel()
    assert nothing.fixed and nothing.planning_arcs(NOMINAL, 7, 24) == [NOMINAL]
    assert nothing.draw_truth(NOMINAL, 7, 5) == NOMINAL
    with pytest.raises(ValueError, match=r"task.spread.raan_deg"):
        Spread(raan_deg=[5.0, -10.0])
    with pytest.raises(ValueError, match=r"task.spread.arg_lat0_deg"):
        Spread(arg_lat0_deg=3.0)


def test_attitude_errors_hold_a_fixed_misalignment_plus_white_noise_of_their_sigmas():
    a = AttitudeError(noise_arcsec=(6.0, 6.0, 40.0), misalignment_arcsec=80.0)
    fixed = np.array([a.draw(3000, rng_for(0, 2, j)).mean(axis=0) for j in range(400)]) / ARCSEC
    assert fixed.std(axis=0) == pytest.approx([80.0] * 3, rel=0.1)  # the misalignment: one draw per realization
    one = a.draw(3000, rng_for(0, 2, 7)) / ARCSEC
    assert (one - one.mean(axis=0)).std(axis=0) == pytest.approx([6.0, 6.0, 40.0], rel=0.05)
    assert a.sigma_arcsec == pytest.approx(np.hypot(6.0, 80.0))


def test_small_rotation_turns_by_its_angle_about_its_axis():
    phi = np.array([1e-4, -2e-4, 3e-4])
    R = small_rotation(phi)
    assert pytest.approx(np.eye(3), abs=1e-12) == R @ R.T
    assert np.arccos((np.trace(R) - 1) / 2) == pytest.approx(np.linalg.norm(phi), rel=1e-6)
    assert R @ phi == pytest.approx(phi, abs=1e-15)  # the axis is fixed
    assert small_rotation(np.zeros(3)) == pytest.approx(np.eye(3))


def test_a_pointing_error_moves_the_orthographic_patch_by_altitude_times_angle():
    cam = OrthoCamera()
    r = np.array([[R_MOON + 100e3, 0.0, 0.0]])
    eps = 100 * ARCSEC
    poses, told = perturbed_attitudes(cam, r, np.array([[eps, 0.0, 0.0]]))
    centre = cam.rays_to_surface(poses[0], np.array([[128.0, 128.0]]))[0][0]
    nominal = cam.rays_to_surface(nadir_pose(r[0]), np.array([[128.0, 128.0]]))[0][0]
    assert np.linalg.norm(centre - nominal) == pytest.approx(100e3 * eps, rel=1e-3)
    assert told[0] == pytest.approx(nadir_pose(r[0]).C)  # the filter still assumes the nadir patch
    # pinhole: the image is the true nadir view; the filter is told the erroneous attitude
    poses, told = perturbed_attitudes(PinholeCamera(), r, np.array([[eps, 0.0, 0.0]]))
    assert pytest.approx(nadir_pose(r[0]).C) == poses[0].C
    assert np.arccos((np.trace(told[0] @ poses[0].C.T) - 1) / 2) == pytest.approx(eps, rel=1e-4)


def test_catalog_errors_move_centres_and_diameters_by_their_sigmas():
    n = 20000
    cat = pd.DataFrame({"lat": np.zeros(n), "lon": np.full(n, 10.0), "diameter_km": np.full(n, 8.0)})
    out = CatalogError(position_sigma_m=150.0, diameter_sigma_m=80.0).perturb(cat, rng_for(0, 3, 0), R_MOON)
    north = np.radians(out["lat"] - cat["lat"]) * R_MOON
    east = np.radians(out["lon"] - cat["lon"]) * R_MOON
    assert north.std() == pytest.approx(150.0, rel=0.03) and east.std() == pytest.approx(150.0, rel=0.03)
    assert ((out["diameter_km"] - cat["diameter_km"]) * 1e3).std() == pytest.approx(80.0, rel=0.03)
    own = cat.assign(position_sd_m=10.0)  # a catalog's own uncertainty column wins over the default
    moved = CatalogError(position_sigma_m=150.0).perturb(own, rng_for(0, 3, 0), R_MOON)
    assert (np.radians(moved["lat"] - cat["lat"]) * R_MOON).std() == pytest.approx(10.0, rel=0.05)


def test_catalog_errors_of_a_subset_do_not_depend_on_the_other_craters():
    # truth j's catalog errors are drawn over its own craters: adding other truths' craters must not change them
    rng = np.random.default_rng(5)
    n = 300
    big = pd.DataFrame({"lat": rng.uniform(-5, 5, n), "lon": rng.uniform(0, 10, n), "diameter_km": np.full(n, 4.0)})
    mine = np.zeros(n, bool)
    mine[::3] = True
    err = CatalogError(position_sigma_m=150.0, diameter_sigma_m=80.0)
    in_big = err.perturb(big, rng_for(0, 3, 7), R_MOON, rows=mine)
    alone = err.perturb(big[mine].reset_index(drop=True), rng_for(0, 3, 7), R_MOON)
    np.testing.assert_array_equal(in_big[mine].reset_index(drop=True)[["lat", "lon", "diameter_km"]], alone)
    pd.testing.assert_frame_equal(in_big[~mine], big[~mine])  # the others keep their true values
    assert (in_big.loc[mine, "lat"] != big.loc[mine, "lat"]).all()
    with pytest.raises(ValueError, match="mask of 300"):
        err.perturb(big, rng_for(0, 3, 7), R_MOON, rows=mine[:10])


def test_intrinsics_error_scales_the_filters_camera_only():
    cam = PinholeCamera()
    out = IntrinsicsError(scale_sigma=1e-3).perturb(cam, rng_for(0, 4, 0))
    assert out.f != cam.f and abs(out.f / cam.f - 1) < 5e-3
    ortho = OrthoCamera()
    assert IntrinsicsError(scale_sigma=1e-3).perturb(ortho, rng_for(0, 4, 1)).gsd != ortho.gsd


def _compose(tmp_path, *overrides):
    from trn.bench.navigation import _compose

    return _compose(["+experiment=mc_5km", "world=synthetic_tiny", f"paths.output_dir={tmp_path}", *overrides])


def test_two_trials_on_different_truths_get_different_detections_and_reuse_them(tmp_path):
    from trn.sim.setup import build_monte_carlo, setup_of

    cfg = _compose(tmp_path, "measurement=cnn", "detector=hough")
    setup = {**setup_of(cfg.task), "frames": 6, "realizations": 2}
    mc, _ = build_monte_carlo(cfg, **setup, progress=False)
    assert mc.realizations == 2
    a, b = (mc.truths[j] for j in range(2))
    assert not np.allclose(a.x_true[:, 3:], b.x_true[:, 3:])  # two trajectories
    assert any(len(a.source.frames[k]["x"]) != len(b.source.frames[k]["x"])
               or not np.allclose(a.source.frames[k]["x"], b.source.frames[k]["x"]) for k in range(6))  # fmt: skip
    assert not np.allclose(a.navigator.index.catalog["lat"], b.navigator.index.catalog["lat"])  # own catalog errors
    cached = sorted((tmp_path / "cache" / "truths").glob("detections-*.parquet"))
    assert len(cached) == 2
    stamps = [p.stat().st_mtime_ns for p in cached]
    mc2, _ = build_monte_carlo(cfg, **setup, progress=False)  # the same truths: detections read, not redone
    assert [p.stat().st_mtime_ns for p in cached] == stamps
    assert np.allclose(mc2.truths[1].source.frames[3]["x"], b.source.frames[3]["x"])
    # trial i flies truth i mod K, and says so
    assert [int(mc.run_trial(i)["realization"].iloc[0]) for i in range(3)] == [0, 1, 0]


def test_a_truths_catalog_errors_do_not_depend_on_how_many_truths_share_the_run(tmp_path):
    # truth 1 with 2 truths and with 3: the same erroneous craters (the third truth only adds craters of its own)
    from trn.sim.setup import build_monte_carlo, setup_of

    cfg = _compose(tmp_path, "measurement=simulated")
    setup = {**setup_of(cfg.task), "frames": 6}

    def told(K):
        mc, _ = build_monte_carlo(cfg, **{**setup, "realizations": K}, progress=False, bounds=False)
        cat = mc.truths[1].navigator.index.catalog
        return set(map(tuple, cat[["lat", "lon", "diameter_km"]].to_numpy().round(12).tolist()))

    two, three = told(2), told(3)
    assert len(two) > 50 and two <= three and len(three) > len(two)


def test_a_truths_cached_detections_split_into_frames_keep_empty_frames_and_dtypes():
    from trn.sim.setup import _per_frame

    table = pd.DataFrame({"x": [1.0, 2.0, 3.0, 4.0], "y": [5.0, 6.0, 7.0, 8.0],
                          "score": np.float32([0.9, 0.8, 0.7, 0.6]), "frame": [2, 0, 0, 2]})  # fmt: skip
    frames = _per_frame(table, 4)
    assert [len(f["x"]) for f in frames] == [2, 0, 2, 0]
    np.testing.assert_array_equal(frames[0]["x"], [2.0, 3.0])  # in the table's order within a frame
    np.testing.assert_array_equal(frames[2]["y"], [5.0, 8.0])
    assert set(frames[1]) == {"x", "y", "score"} and frames[1]["score"].dtype == np.float32


def test_the_truths_bounds_from_workers_equal_the_serial_ones_and_are_kept_for_a_rerun(tmp_path):
    from trn.sim.setup import PARALLEL_BOUNDS, build_monte_carlo, setup_of

    cfg = _compose(tmp_path, "measurement=simulated")  # no images: the truths' set-up costs little
    setup = {**setup_of(cfg.task), "frames": 6, "realizations": PARALLEL_BOUNDS}
    folder = tmp_path / "bounds"
    _, pooled = build_monte_carlo(cfg, **setup, progress=False, bound_folder=folder, workers=2)
    kept = sorted(folder.glob("bound_*.parquet"))
    assert len(kept) == PARALLEL_BOUNDS
    _, serial = build_monte_carlo(cfg, **setup, progress=False, workers=1)
    assert list(pooled.columns) == list(serial.columns) and len(pooled) == 6
    np.testing.assert_allclose(pooled.to_numpy(), serial.to_numpy(), rtol=1e-9)
    stamps = [p.stat().st_mtime_ns for p in kept]
    kept[3].unlink()  # one lost: only it is computed again
    _, again = build_monte_carlo(cfg, **setup, progress=False, bound_folder=folder, workers=2)
    assert [p.stat().st_mtime_ns for i, p in enumerate(kept) if i != 3] == stamps[:3] + stamps[4:]
    assert kept[3].exists()
    np.testing.assert_allclose(again.to_numpy(), serial.to_numpy(), rtol=1e-9)

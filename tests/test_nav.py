"""Navigation: dynamics, Jacobians, the EKF's convergence and consistency, the matchers, the Monte Carlo."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from tests.conftest import run_trn
from tests.orbits import circular_orbit
from trn.data.catalog.index import CraterIndex
from trn.geo.cameras import OrthoCamera, PinholeCamera, nadir_pose
from trn.geo.constants import R_MOON
from trn.geo.frames import latlon_to_unit, unit_to_latlon
from trn.match import HungarianMatcher, QuadrantMatcher
from trn.nav import dynamics
from trn.nav.measurements import CraterMeasurement
from trn.nav.navigator import CraterNavigator
from trn.sim.bound import simulated_system_bound
from trn.sim.montecarlo import InitialError, MonteCarlo, run_trials
from trn.sim.setup import truth_states
from trn.sim.sources import SimulatedSource, truth_in_view
from trn.sim.summary import bound_curves, nees_band, per_frame


def _state(lat=0.3, lon=2.8, alt=100e3, speed=1633.0):
    r = latlon_to_unit(lat, lon) * (R_MOON + alt)
    north = nadir_pose(r).C[1] * -1
    return np.concatenate([north * speed, r])


def test_transition_jacobian_matches_finite_differences():
    x = _state()
    for omega, integrator in [(0.0, "kinematic"), (dynamics.OMEGA_MOON, "kinematic"), (dynamics.OMEGA_MOON, "rk4")]:
        F = dynamics.transition_jacobian(x, 1.0, omega=omega, integrator=integrator)
        f = lambda s, w=omega, m=integrator: dynamics.propagate(s, 1.0, omega=w, integrator=m)  # noqa: E731
        num = np.zeros((6, 6))
        for j in range(6):
            h = 1.0  # f is linear in v; in r, 1 m is small against 1,800 km
            d = np.zeros(6)
            d[j] = h
            num[:, j] = (f(x + d) - f(x - d)) / (2 * h)
        np.testing.assert_allclose(F, num, rtol=1e-6, atol=1e-9)


def test_rk4_step_follows_the_truth_and_the_kinematic_step_drifts_along_track():
    truth = dynamics.truth_orbit(n=50, inclination_deg=85.0, raan_deg=165.0)
    x, _, _ = truth_states(truth)
    for integrator, max_dv in (("rk4", 1e-9), ("kinematic", 1e-3)):
        dv = np.array([dynamics.propagate(x[k], 1.0, integrator=integrator) - x[k + 1] for k in range(49)])[:, :3]
        assert np.abs(dv).max() < max_dv
    along = (dv * x[:-1, :3]).sum(axis=1) / np.linalg.norm(x[:-1, :3], axis=1)
    assert along.mean() == pytest.approx(6.45e-4, rel=0.02)  # |da/dt| dt^2 / 2 = omega_orbit^2 |v| / 2, every step
    Phi = dynamics.truth_transition(x[:3], 1.0)
    d = np.zeros(6)
    d[3] = 10.0  # 10 m off the truth: the (rk4 ~ exact) flow moves by the transition matrix, to second order
    np.testing.assert_allclose(
        dynamics.propagate(x[0] + d, 1.0) - dynamics.propagate(x[0], 1.0), Phi[0] @ d, rtol=1e-6, atol=1e-9
    )


def test_truth_orbit_matches_the_analytic_circular_orbit_and_descends_when_asked():
    kw = dict(n=300, dt_s=1.0, altitude_km=100.0, inclination_deg=85.0, raan_deg=165.0, arg_lat0_deg=10.0)
    a, b = dynamics.truth_orbit(**kw), circular_orbit(**kw)
    pos = lambda f: f[["x", "y", "z"]].to_numpy()  # noqa: E731
    vel = lambda f: f[["vx", "vy", "vz"]].to_numpy()  # noqa: E731
    assert np.abs(pos(a) - pos(b)).max() < 1e-3  # metres
    assert np.abs(vel(a) - vel(b)).max() < 1e-6
    d = dynamics.truth_orbit(**kw, perilune_altitude_km=20.0)
    assert d["alt_km"].iloc[0] == pytest.approx(100.0, abs=1e-6)
    assert d["alt_km"].is_monotonic_decreasing and d["alt_km"].iloc[-1] < 99.0
    with pytest.raises(ValueError, match="perilune_altitude_km"):
        dynamics.truth_orbit(n=3, perilune_altitude_km=150.0)


@pytest.mark.parametrize("camera,attitude", [(OrthoCamera(), "nadir"), (PinholeCamera(fov_deg=53.13), "known")])
def test_analytic_and_numerical_measurement_jacobians_agree(camera, attitude):
    x = _state(lat=-0.4, lon=-1.1)
    pose = nadir_pose(x[3:])
    uv = np.array([[30.0, 40.0], [128.0, 128.0], [200.0, 90.0], [240.0, 250.0]])
    pts, ok = camera.rays_to_surface(pose, uv)
    assert ok.all()
    model = CraterMeasurement(camera, attitude, jacobian="numerical")
    C = pose.C if attitude == "known" else None
    np.testing.assert_allclose(model.h(x, pts, C).reshape(-1, 2), uv, atol=1e-6)  # h is the renderer's camera
    Hn = model.H_numerical(x, pts, C)
    Ha = model.H_analytic(x, pts, C)
    np.testing.assert_allclose(Ha, Hn, rtol=1e-5, atol=1e-10)
    assert np.abs(Ha[:, 3:]).max() > 0 and not Ha[:, :3].any()  # pixels depend on r, not v


def test_orthographic_camera_refuses_a_known_attitude():
    with pytest.raises(ValueError, match="orthographic"):
        CraterMeasurement(OrthoCamera(), attitude="known")


def _random_catalog(x_track: np.ndarray, per_image: float = 30.0, seed: int = 0) -> CraterIndex:
    """Craters 4-20 km across (10-50 px in a 100 km patch), about `per_image` in each 100 km frame, in a
    band 120 km wide around a ground track."""
    rng = np.random.default_rng(seed)
    length_km = (
        np.linalg.norm(np.diff(x_track[:, 3:], axis=0), axis=1).sum() * R_MOON / np.linalg.norm(x_track[0, 3:]) / 1e3
    )
    n = int(per_image * (length_km + 120.0) * 120.0 / 1e4)
    lat0, lon0 = unit_to_latlon(x_track[:, 3:])
    k = rng.integers(0, len(lat0), n)
    half = np.degrees(60e3 / R_MOON)
    lat = np.degrees(lat0[k]) + rng.uniform(-half, half, n)
    lon = np.degrees(lon0[k]) + rng.uniform(-half, half, n) / np.cos(lat0[k])
    d = rng.uniform(4.0, 20.0, n)
    return CraterIndex(pd.DataFrame({"id": [f"T{i}" for i in range(n)], "lat": lat, "lon": lon, "diameter_km": d}))


def _model_truth(n: int = 200) -> pd.DataFrame:
    """A truth that follows the filter's own motion model exactly (no model error)."""
    frames = dynamics.truth_orbit(n=1, inclination_deg=85.0, raan_deg=165.0)
    x = np.array([*frames[["vx", "vy", "vz"]].iloc[0], *frames[["x", "y", "z"]].iloc[0]])
    xs = [x]
    for _ in range(n - 1):
        xs.append(dynamics.propagate(xs[-1], 1.0))
    xs = np.array(xs)
    return pd.DataFrame({"frame": np.arange(n), "t": np.arange(n, dtype=float), "vx": xs[:, 0], "vy": xs[:, 1],
                         "vz": xs[:, 2], "x": xs[:, 3], "y": xs[:, 4], "z": xs[:, 5]})  # fmt: skip


def _monte_carlo(sigma_px, r_scale=1.0, adaptive=True, sigma_acc=3e-3, n=200, matcher=None, filter_sigma_px=None,
                 truth=None, integrator="rk4", nav: dict | None = None, **source):  # fmt: skip
    camera = OrthoCamera()
    x_true, t, C = truth_states(_model_truth(n) if truth is None else truth)
    index = _random_catalog(x_true)
    src = SimulatedSource(sigma_px=sigma_px, min_diameter_px=10.0, **source)
    src.prepare(truth_in_view(index, camera, x_true[:, 3:]))
    navigator = CraterNavigator(camera, index, matcher or HungarianMatcher(), dt=1.0,
                                sigma_px=filter_sigma_px or sigma_px, r_scale=r_scale, sigma_acc=sigma_acc,
                                adaptive_r=adaptive, altimeter_sigma_m=1.0, integrator=integrator,
                                **(nav or {}))  # fmt: skip
    return MonteCarlo(navigator, src, x_true, t, C, InitialError("fixed", 5.0, 10.0), altimeter_sigma_m=1.0, seed=3)


def test_ekf_converges_to_the_truth_with_a_perfect_detector():
    mc = _monte_carlo(sigma_px=0.0, filter_sigma_px=0.05, sigma_acc=1e-4, n=120)
    run = mc.run_trial(0)
    assert run["err_pos_prior"].iloc[0] == pytest.approx(5000.0)
    assert run["healthy"].all() and (run["correct"] == run["used"]).all()
    assert run["err_pos"].iloc[-1] < 1.0 and run["err_vel"].iloc[-1] < 0.05
    assert run["err_pos"].iloc[-1] < run["sig3_pos"].iloc[-1]


def test_nees_stays_inside_its_95_percent_band(tmp_path):
    mc = _monte_carlo(sigma_px=0.5, r_scale=1.0, adaptive=False, sigma_acc=1e-4, n=150)
    table, ran = run_trials(mc, 24, tmp_path / "trials", n_jobs=1, progress=False)
    stats = per_frame(table)
    lo, hi = nees_band(24)
    inside = ((stats["nees"] >= lo) & (stats["nees"] <= hi)).mean()
    assert inside >= 0.85, f"mean NEES inside its band on {inside:.0%} of frames"
    assert 4.5 < stats["nees"].iloc[20:].mean() < 7.5
    # ... and so are its parts: position and velocity 3 dof each, the radial position 1
    assert 2.2 < stats["nees_pos"].iloc[20:].mean() < 3.8 and 2.2 < stats["nees_vel"].iloc[20:].mean() < 3.8
    assert 0.6 < stats["nees_alt"].iloc[20:].mean() < 1.4
    # ... and along the local axes, 1 dof each, with no bias the trials share
    for part in ("pos", "vel"):
        for axis in ("up", "along", "cross"):
            assert 0.5 < stats[f"nees_{part}_{axis}"].iloc[20:].mean() < 1.6, (part, axis)
    assert np.allclose(table["nees_pos_up"], table["nees_alt"], equal_nan=True)  # the radial NEES, twice


def test_nees_in_band_and_error_at_the_bound_on_the_true_orbit(tmp_path):
    """The truth integrated accurately (not the filter's model), no process noise: the rk4 filter with a
    small Q is consistent and its error reaches the truth-dynamics bound."""
    truth = dynamics.truth_orbit(n=120, inclination_deg=85.0, raan_deg=165.0)
    n_trials = 16
    mc = _monte_carlo(sigma_px=0.5, sigma_acc=1e-5, adaptive=False, truth=truth)
    table, _ = run_trials(mc, n_trials, tmp_path / "trials", n_jobs=1, progress=False)
    stats = per_frame(table)
    lo, hi = nees_band(n_trials)
    inside = ((stats["nees"] >= lo) & (stats["nees"] <= hi)).mean()
    assert inside >= 0.85, f"mean NEES inside its band on {inside:.0%} of frames"
    bound = bound_curves(simulated_system_bound(mc, 0.5, dynamics.OMEGA_MOON), mc.x_true)
    steady = slice(80, None)
    ratio = np.sqrt((stats["rms_pos"][steady] ** 2).mean() / (bound["pcrb_pos"][steady] ** 2).mean())
    # ~2 horizontal axes x 16 trials of slowly varying error: the RMS is known to ~12%; 3 sigma below 1
    assert 0.65 < ratio < 1.25, f"steady RMS error / bound = {ratio:.2f}"


def _constructed_frame(seed=0, shift=(12.0, -7.0)):
    rng = np.random.default_rng(seed)
    pred = {"catalog_row": np.arange(40), "x": rng.uniform(10, 246, 40), "y": rng.uniform(10, 246, 40),
            "a": rng.uniform(5, 20, 40)}  # fmt: skip
    det = {k: v.copy() for k, v in pred.items()}
    det["x"] = det["x"] + shift[0] + rng.normal(0, 0.3, 40)
    det["y"] = det["y"] + shift[1] + rng.normal(0, 0.3, 40)
    return pred, det


def test_hungarian_finds_the_right_pairs_under_a_large_shift_and_rejects_a_planted_outlier():
    pred, det = _constructed_frame()
    det["x"][5] += 9.0  # planted: one detection 9 px off the common shift
    m = HungarianMatcher().match(det, pred, k=0)
    assert 5 not in m.det
    assert len(m) >= 35 and (m.det == m.cat).all()
    np.testing.assert_allclose(m.translation, [12.0, -7.0], atol=0.3)
    tight = HungarianMatcher().match(det, pred, k=100)  # tight phase: a 14 px shift is too far
    assert len(tight) == 0


def test_quadrant_spread_picks_four_spread_fixes_and_rejects_an_outlier():
    pred, det = _constructed_frame(shift=(1.0, 0.5))
    m = QuadrantMatcher(tau_px=3.0).match(det, pred)
    assert len(m) == 4 and (m.det == m.cat).all()
    chosen = np.column_stack([det["x"][m.det], det["y"][m.det]])
    assert (chosen[:, 0] < 128).sum() == 2 and (chosen[:, 1] < 128).sum() == 2  # one per quadrant
    worst = m.det[0]
    det["x"][worst] += 6.0  # now no catalog crater lies within tau of it
    m2 = QuadrantMatcher(tau_px=3.0).match(det, pred)
    # The moved one is left out, not paired with a wrong crater; four correct fixes are still found.
    assert worst not in m2.det
    assert len(m2) == 4 and (m2.det == m2.cat).all()


def test_monte_carlo_resumes_only_the_missing_trials(tmp_path):
    mc = _monte_carlo(sigma_px=0.4, n=40)
    folder = tmp_path / "trials"
    full, ran = run_trials(mc, 4, folder, n_jobs=1, progress=False)
    assert ran == 4
    (folder / "trial_00002.parquet").unlink()
    again, ran = run_trials(mc, 4, folder, n_jobs=1, progress=False)
    assert ran == 1
    pd.testing.assert_frame_equal(full, again)


def test_mc_5km_runs_end_to_end_in_simulated_mode(outdir):
    proc = run_trn("+experiment=mc_5km", "measurement=simulated", "world=synthetic_tiny", "task.n_trials=3",
                   "task.frames=40", "task.n_jobs=2", "task.publish_dir=null", "task.error_correlation_time_s=5",
                   output_dir=outdir)  # fmt: skip
    assert proc.returncode == 0, proc.stderr[-3000:]
    run_dir = next(outdir.glob("runs/*/*/metrics.json")).parent
    table = pd.read_csv(run_dir / "summary.csv").set_index("quantity")
    final = table.loc["final 3D position error (m, mean)"]
    assert final["paper"] == "a few hundred m" and "a few hundred m" in proc.stdout
    metrics = json.loads(next(outdir.glob("runs/*/*/metrics.json")).read_text())
    assert metrics["trials"] == 3 and metrics["frames"] == 40
    assert metrics["truth_gravity_degree"] == 20  # conf/data/paper.yaml: the GRGM900C truth
    assert metrics["final_pos_mean_m"] < metrics["initial_pos_mean_m"]
    assert float(final["trn"]) == pytest.approx(metrics["final_pos_mean_m"])
    assert float(table.loc["initial 3D position error (m, mean)", "trn"]) == pytest.approx(
        metrics["initial_pos_mean_m"]
    )
    assert 0 <= metrics["nees_in_band_fraction"] <= 1 and 0 <= metrics["inside_3sigma_fraction"] <= 1
    # AR(1) errors of a 5 s correlation time carry less information than white ones: a higher bound; the
    # catalog's and the camera misalignment's errors, which no number of frames averages out, higher still
    assert metrics["pcrb_ar1_steady_pos_m"] > 1.5 * metrics["pcrb_steady_pos_m"] > 0
    assert metrics["pcrb_correlated_steady_pos_m"] > metrics["pcrb_ar1_steady_pos_m"]
    assert (run_dir / "per_frame.csv").is_file() and (run_dir / "summary.csv").is_file()


def test_adaptive_r_inflates_r_by_the_excess_nis_and_only_when_asked():
    from trn.nav.ekf import update

    x, P, H = np.zeros(2), np.eye(2), np.eye(2)
    R = np.eye(2) * 0.5
    z = np.array([6.0, 0.0])  # NIS = 36 / 1.5 = 24 over 2 measurements: 12x its expectation
    _, _, plain = update(x, P, z, H @ x, H, R)
    x_a, P_a, adapted = update(x, P, z, H @ x, H, R, adaptive=True)
    assert plain.scale == 1.0 and adapted.scale == pytest.approx(plain.nis / 2) == pytest.approx(12.0)
    # The gain is the one of R * scale: K = P (P + 6 I)^-1 = I / 7.
    np.testing.assert_allclose(x_a, z / 7.0)
    np.testing.assert_allclose(P_a, np.eye(2) * (6 / 7), atol=1e-12)
    _, _, small = update(x, P, np.array([0.5, 0.0]), H @ x, H, R, adaptive=True)
    assert small.scale == 1.0  # an innovation within its spread leaves R alone


def _overconfident_frame(adaptive: bool, outlier_px: float = 0.0):
    """Frame 0 seen from 2 km off the truth by a filter whose P claims 1 m: a common residual of ~5 px."""
    from trn.nav.navigator import Frame

    mc = _monte_carlo(sigma_px=0.3, adaptive=adaptive, n=3)
    det = {k: v.copy() for k, v in mc.source.true_detections(0).items()}
    det["x"] = det["x"] + outlier_px * (np.arange(len(det["x"])) == 0)
    r = mc.x_true[0, 3:]
    east = np.cross([0.0, 0.0, 1.0], r)
    x = mc.x_true[0] + np.concatenate([np.zeros(3), 2e3 * east / np.linalg.norm(east)])  # horizontal: seen
    P = np.diag([1.0] * 6)
    x_new, P_new, info = mc.navigator.update(x, P, Frame(detections=det, C=mc.C[0]), 0)
    return mc, det, x, x_new, info


def test_an_overconfident_filter_regates_on_the_common_residual_and_absorbs_it_with_adaptive_r():
    # One detection 2 px off the common shift: the matcher keeps its pair, the relative gate does not.
    mc, det, x, x_new, info = _overconfident_frame(adaptive=True, outlier_px=2.0)
    assert info.matched == len(det["x"]) >= 10 and info.regated
    assert info.used == info.matched - 1 and info.correct == info.used
    assert info.r_scale > 10 and not info.rejected_update
    err = lambda s: np.linalg.norm(s[3:] - mc.x_true[0, 3:])  # noqa: E731
    assert err(x_new) < err(x)  # pulled toward the truth, not away


def test_without_adaptive_r_an_inconsistent_update_is_refused():
    _, _, x, x_new, info = _overconfident_frame(adaptive=False)
    assert info.regated and info.used > 0 and info.rejected_update and info.r_scale == 1.0
    np.testing.assert_array_equal(x_new, x)


def test_a_lone_pair_that_fails_the_gate_is_refused_not_regated():
    # The same overconfident frame with one or two of its detections: no agreement among the pairs to trust,
    # so the gate's refusal stands (one regated wrong pair a frame walked a trial of mc_1km_500_guarded off).
    from trn.nav.navigator import REGATE_MIN_PAIRS, Frame

    mc = _monte_carlo(sigma_px=0.3, adaptive=True, n=3)
    full = mc.source.true_detections(0)
    r = mc.x_true[0, 3:]
    east = np.cross([0.0, 0.0, 1.0], r)
    x = mc.x_true[0] + np.concatenate([np.zeros(3), 2e3 * east / np.linalg.norm(east)])
    P = np.diag([1.0] * 6)
    for n in range(1, REGATE_MIN_PAIRS + 1):
        det = {k: v[:n].copy() for k, v in full.items()}
        x_new, P_new, info = mc.navigator.update(x, P, Frame(detections=det, C=mc.C[0]), 0)
        assert info.matched == n
        if n < REGATE_MIN_PAIRS:
            assert not info.regated and info.used == 0
            np.testing.assert_array_equal(x_new, x)
            np.testing.assert_array_equal(P_new, P)
        else:  # from three pairs on, the common residual is trusted as before
            assert info.regated and info.used == n


def test_few_fixes_are_refused_while_the_prediction_is_wider_than_the_matchers_reach():
    # At the truth with a 3 km prior (~8 px in the image): one or two fixes are used by default and refused
    # with few_fix_sigma_px = 3; a tight prior (10 m) uses them either way, and three fixes are never refused.
    from trn.nav.navigator import Frame

    mc = _monte_carlo(sigma_px=0.3, adaptive=True, n=3)
    nav, full, x = mc.navigator, mc.source.true_detections(0), mc.x_true[0].copy()
    wide, tight = np.diag([1.0] * 3 + [3e3**2] * 3), np.diag([1.0] * 3 + [10.0**2] * 3)
    used = {}
    for limit in (None, 3.0):
        nav.few_fix_sigma_px = limit
        for n in (1, 2, 3):
            det = {k: v[:n].copy() for k, v in full.items()}
            for name, P in (("wide", wide), ("tight", tight)):
                used[limit, n, name] = nav.update(x, P, Frame(detections=det, C=mc.C[0]), 0)[2].used
    assert all(used[None, n, name] == n for n in (1, 2, 3) for name in ("wide", "tight"))
    assert used[3.0, 1, "wide"] == used[3.0, 2, "wide"] == 0 and used[3.0, 3, "wide"] == 3
    assert used[3.0, 1, "tight"] == 1 and used[3.0, 2, "tight"] == 2


def test_frames_with_no_fix_hand_the_matcher_a_fresh_start_until_one_is_used():
    # reacquire_frames = 3: after three frames in a row with no fix the matcher sees k = 0 (its acquisition mode)
    # until a frame uses a fix; a trial's first frame (k = 0) starts the count afresh; null: k as it is.
    from trn.nav.navigator import Frame

    mc = _monte_carlo(sigma_px=0.3, adaptive=True, n=3)
    nav, full, x = mc.navigator, mc.source.true_detections(0), mc.x_true[0].copy()
    tight = np.diag([1.0] * 3 + [10.0**2] * 3)
    none = {k: v[:0].copy() for k, v in full.items()}
    seen, real = [], nav.matcher

    class Spy:
        def match(self, det, pred, k):
            seen.append(k)
            return real.match(det, pred, k)

    nav.matcher = Spy()
    plan = [none] * 5 + [full, full, none]  # frames 0-4 unfed, 5 and 6 fed, 7 unfed
    for limit in (None, 3):
        nav.reacquire_frames, seen[:] = limit, []
        used = [nav.update(x, tight, Frame(detections=d, C=mc.C[0]), k)[2].used for k, d in enumerate(plan)]
        assert used[5] > 0 and used[6] > 0 and used[7] == 0
        expected = list(range(8)) if limit is None else [0, 1, 2, 0, 0, 0, 6, 7]
        assert seen == expected, (limit, seen)
    nav.update(x, tight, Frame(detections=none, C=mc.C[0]), 0)  # a new trial: its own count
    nav.update(x, tight, Frame(detections=none, C=mc.C[0]), 1)
    assert seen[-2:] == [0, 1]
    with pytest.raises(ValueError, match="filter.reacquire_frames=0"):
        _monte_carlo(sigma_px=0.3, n=3, nav={"reacquire_frames": 0})


def _trial_table(errors: dict[int, list[float]], n: int) -> pd.DataFrame:
    """Monte Carlo rows as `MonteCarlo.run_trial` writes them: a trial that stopped has NaN rows after."""
    from trn.sim.montecarlo import COLUMNS

    rows = []
    for trial, errs in errors.items():
        for k in range(n):
            row = dict.fromkeys(COLUMNS, np.nan) | {"trial": trial, "frame": k, "t": float(k)}
            if k < len(errs):
                e = errs[k]
                row |= {"err_pos_prior": e + 1, "err_pos": e, "err_horiz": e * 0.6, "err_alt": -e * 0.8,
                        "err_vel": e / 100, "sig3_pos": 3 * e, "sig3_horiz": 2 * e, "sig3_alt": 2 * e,
                        "sig3_vel": 0.03 * e, "nees": 6.0, "matched": 10, "used": 8, "correct": 6}  # fmt: skip
            rows.append(row)
    return pd.DataFrame(rows, columns=COLUMNS)


def test_summarize_counts_a_stopped_trial_where_it_stopped():
    from trn.sim.summary import summarize

    n = 10
    table = _trial_table(
        {
            0: [1000.0 - 100 * k for k in range(n)],  # converges to 100 m
            1: [50.0] * n,  # converged from the start
            2: [3000.0, 9000.0, 250e3],
        },
        n,
    )  # fmt: skip  (diverged at frame 2)
    stats = per_frame(table)
    m = summarize(table, stats, steady_fraction=0.2, converged_m=500.0)
    assert m["trials"] == 3 and m["frames"] == n
    assert m["initial_pos_mean_m"] == pytest.approx((1001 + 51 + 3001) / 3)
    assert m["final_pos_mean_m"] == pytest.approx((100 + 50 + 250e3) / 3)  # the diverged one counts
    assert m["final_alt_mean_m"] == pytest.approx(0.8 * (100 + 50 + 250e3) / 3)
    assert m["diverged_trials"] == 1 and m["converged_fraction"] == pytest.approx(2 / 3)
    # Steady state: the last 20 % of the frames (8 and 9), over the trials still running there.
    assert m["steady_pos_mean_m"] == pytest.approx(np.mean([(200 + 50) / 2, (100 + 50) / 2]))
    assert m["matches_per_frame"] == 8 and m["correct_match_fraction"] == pytest.approx(0.75)
    lo, hi = nees_band(3)
    assert lo < 6 < hi and m["nees_in_band_fraction"] == 1.0  # each frame against the band of its trials alive

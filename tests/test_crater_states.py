"""Per-crater error states (issue 17): a crater's persistent error (its catalog position error, the detector's
bias for it) estimated beside [v, r] while it is in view. They make the filter consistent where white R is
overconfident, and the bound of the same error model is the filter's own covariance on a linear system."""

from __future__ import annotations

import numpy as np
import pytest

from tests.test_nav import _monte_carlo
from trn.data.catalog.index import CraterIndex
from trn.nav.navigator import Frame
from trn.sim.bound import crater_state_bound
from trn.sim.montecarlo import Truth, run_trials
from trn.sim.summary import nees_band, per_frame
from trn.sim.truths import CatalogError

CATALOG_SIGMA_M = 300.0  # 0.77 px in the 100 km patch: three times the white pixel error below


def _with_catalog_errors(mc, realizations: int, nav_kw: dict):
    """The Monte Carlo flown on `realizations` copies of its truth, each with its own erroneous catalog for
    the filter (the images keep the true craters): a persistent error per crater, as the setup makes it."""
    nav = mc.navigator
    for key, value in nav_kw.items():
        setattr(nav, key, value)
    truths = []
    for j in range(realizations):
        wrong = CatalogError(CATALOG_SIGMA_M, 0.0).perturb(nav.index.catalog, np.random.default_rng(100 + j),
                                                           nav.index.radius)  # fmt: skip
        truths.append(Truth(mc.x_true, mc.t, mc.C, mc.source, nav.with_view(CraterIndex(wrong), nav.camera)))
    mc.truths = truths
    return mc


def _inside_band(mc, n_trials, folder):
    table, _ = run_trials(mc, n_trials, folder, n_jobs=1, progress=False)
    stats = per_frame(table)
    lo, hi = nees_band(n_trials)
    return float(((stats["nees"] >= lo) & (stats["nees"] <= hi)).iloc[10:].mean()), stats


@pytest.mark.slow  # 40-60 s: two 12-trial Monte Carlos; `make test-slow` (CI runs it)
def test_crater_states_make_the_filter_consistent_with_catalog_errors_that_white_r_ignores(tmp_path):
    n_trials = 12
    common = dict(sigma_px=0.25, sigma_acc=1e-5, adaptive=False, n=80)
    white = _with_catalog_errors(_monte_carlo(**common), n_trials, {})
    states = _with_catalog_errors(_monte_carlo(**common), n_trials,
                                  {"landmark_sigma_m": CATALOG_SIGMA_M, "crater_bias_sigma": 0.0})  # fmt: skip
    inside_white, _ = _inside_band(white, n_trials, tmp_path / "white")
    inside_states, stats = _inside_band(states, n_trials, tmp_path / "states")
    assert inside_white < 0.3, f"white R, no catalog error in the model: NEES in band on {inside_white:.0%}"
    assert inside_states >= 0.85, f"crater states: NEES in band on {inside_states:.0%} of frames"
    assert 4.5 < stats["nees"].iloc[20:].mean() < 7.5


@pytest.mark.parametrize("rotation,axes,scale", [(0.0, "pooled", 0.0), (2e-3, "pooled", 0.0), (0.0, "per_axis", 0.0),
                                                 (2e-3, "pooled", 1e-3)])  # fmt: skip
def test_the_crater_state_bound_is_the_filters_covariance_on_an_exact_linear_case(rotation, axes, scale):
    """Perfect detections and the filter's own dynamics, started at the truth: the EKF stays on the truth, so
    its covariance is the covariance recursion of the linear system the bound computes (with and without the
    camera's turn about its boresight and its scale error as states; the common shading offset the same on
    both image axes or its own sigma and time on each)."""
    mc = _monte_carlo(sigma_px=0.0, filter_sigma_px=0.3, sigma_acc=1e-12, adaptive=False, n=60)
    nav = mc.navigator
    nav.crater_bias_sigma, nav.crater_drift_sigma, nav.crater_white_sigma = 0.25, 0.004, 0.2
    nav.landmark_sigma_m, nav.Q = 150.0, np.zeros((6, 6))
    shading, tau = (0.05, 200.0) if axes == "pooled" else (np.array([0.08, 0.02]), np.array([150.0, 30.0]))
    nav.common_blocks = [(0.1, 1.0), (shading, np.exp(-1.0 / tau))]  # pointing offset; shading, Gauss-Markov
    nav.common_drift_sigma = 0.002  # a drift every crater's bias shares
    nav.rotation_sigma, nav.scale_sigma = rotation, scale
    Phi = np.stack([nav.F(x) for x in mc.x_true[:-1]])
    B = crater_state_bound(mc, 0.2, 0.25, 0.004, landmark_sigma_m=150.0, common_sigma_px=0.1,
                           shading_sigma_px=shading, shading_time_s=tau, transitions=Phi,
                           common_drift_sigma_pxps=0.002, rotation_sigma_rad=rotation, scale_sigma=scale)  # fmt: skip
    x, P = nav.initial_state(mc.x_true[0]), nav.initial_covariance(mc.initial.P0())
    rng = np.random.default_rng(0)
    for k in range(len(mc.x_true)):
        det = mc.source.detections(k, rng)
        x, P, info = nav.update(x, P, Frame(detections=det, C=mc.C[k], altitude_m=float(
            np.linalg.norm(mc.x_true[k, 3:]) - nav.radius)), k)  # fmt: skip
        assert info.used == info.matched > 0
        np.testing.assert_allclose(P[:6, :6], B[k], rtol=2e-3, atol=1e-9)
        assert np.linalg.norm(x[3:6] - mc.x_true[k, 3:]) < 1e-3
        # states only for the craters in view
        assert len(x) == 12 + (rotation > 0) + (scale > 0) + 4 * len(nav.bias_rows)
        if k + 1 < len(mc.x_true):
            x, P = nav.predict(x, P)


def test_crater_states_come_and_go_with_the_craters_in_view():
    mc = _monte_carlo(sigma_px=0.2, sigma_acc=1e-5, n=40, nav={"crater_bias_sigma_px": 0.2})
    nav = mc.navigator
    x, P = nav.initial_state(mc.x_true[0]), nav.initial_covariance(mc.initial.P0())
    rng = np.random.default_rng(1)
    seen_rows = []
    for k in range(len(mc.x_true)):
        x, P, info = nav.update(x, P, Frame(detections=mc.source.detections(k, rng), C=mc.C[k]), k)
        assert np.isin(nav.bias_rows, nav.predicted_craters(x, mc.C[k])["catalog_row"]).mean() > 0.9
        assert P.shape == (len(x), len(x)) and info.healthy
        seen_rows.append(set(nav.bias_rows.tolist()))
        x, P = nav.predict(x, P)
    assert seen_rows[0] - seen_rows[-1], "craters that left the view keep their states"
    assert nav.initial_state(mc.x_true[0]).shape == (6,) and len(nav.bias_rows) == 0  # a new flight: none


def test_two_models_of_the_same_correlation_are_refused():
    from trn.nav.navigator import CraterNavigator

    mc = _monte_carlo(sigma_px=0.2, n=5)
    with pytest.raises(ValueError, match="two models of the same correlated error"):
        CraterNavigator(mc.navigator.camera, mc.navigator.index, mc.navigator.matcher, dt=1.0,
                        crater_bias_sigma_px=0.2, error_correlation_time_s=30.0)  # fmt: skip
    with pytest.raises(ValueError, match="crater_drift_sigma_pxps='auto'"):
        CraterNavigator(mc.navigator.camera, mc.navigator.index, mc.navigator.matcher, dt=1.0,
                        crater_bias_sigma_px=0.2, crater_drift_sigma_pxps="auto")  # fmt: skip


def test_auto_crater_keys_are_dropped_when_the_crater_states_are_off():
    """`filter.crater_bias_sigma_px=null` with the experiment's other keys still `auto` (the commands the
    READMEs give for the previous filter): no crater states, and nothing left as the string 'auto'."""
    from trn.sim.setup import crater_state_model

    stats = {"drift_tracks": 10.0, "drift_bias_sigma_px": 0.3, "drift_sigma_pxps": 0.004, "drift_white_sigma_px": 0.2,
             "common_offset_px": 0.03, "common_sigma_px": 0.04, "common_time_s": 80.0}  # fmt: skip
    kw = {"crater_bias_sigma_px": None, "crater_drift_sigma_pxps": "auto", "crater_white_sigma_px": "auto",
          "common_offset_sigma_px": None, "common_bias_sigma_px": "auto", "common_bias_time_s": "auto",
          "landmark_sigma_m": 100.0}  # fmt: skip
    out = crater_state_model((stats, None), kw)
    assert out["crater_bias_sigma_px"] is None and out["crater_drift_sigma_pxps"] is None
    assert out["crater_white_sigma_px"] is None and out["common_offset_sigma_px"] is None
    assert out["common_bias_sigma_px"] == 0.04 and out["common_bias_time_s"] == 80.0
    full = crater_state_model((stats, None), {**kw, "crater_bias_sigma_px": "auto"})
    assert (full["crater_bias_sigma_px"], full["crater_drift_sigma_pxps"]) == (0.3, 0.004)
    white = crater_state_model(None, {**kw, "crater_bias_sigma_px": "auto", "landmark_sigma_m": 0.0})
    assert white["crater_bias_sigma_px"] is None  # white errors, exact catalog: nothing per crater to carry


def test_common_offsets_take_a_sigma_and_time_per_image_axis():
    """filter.common_*: one number for both image axes or [u, v]; an axis of no correlation time is constant;
    a wrong length or a negative sigma is named."""
    from trn.nav.ekf import is_spd
    from trn.nav.navigator import per_axis

    mc = _monte_carlo(sigma_px=0.2, sigma_acc=1e-5, n=5,
                      nav={"common_offset_sigma_px": [0.03, 0.0], "common_bias_sigma_px": [0.07, 0.03],
                           "common_bias_time_s": [140.0, 0.0]})  # fmt: skip
    nav = mc.navigator
    (offset, phi0), (bias, phi) = nav.common_blocks
    np.testing.assert_allclose(offset, [0.03, 1e-3])  # an axis fitted at zero: the floor (a Cholesky factor)
    np.testing.assert_allclose(phi0, [1.0, 1.0])
    np.testing.assert_allclose(bias, [0.07, 0.03])
    np.testing.assert_allclose(phi, [np.exp(-nav.dt / 140.0), 1.0])
    x, P = nav.initial_state(mc.x_true[0]), nav.initial_covariance(mc.initial.P0())
    j = nav.n_dynamic
    np.testing.assert_allclose(np.diag(P)[j : j + 4], [0.03**2, 1e-6, 0.07**2, 0.03**2])
    assert is_spd(P)
    _, P1 = nav.predict(x, P)
    np.testing.assert_allclose(np.diag(P1)[j + 2 : j + 4], [0.07**2, 0.03**2], rtol=1e-9)  # stationary
    np.testing.assert_allclose(per_axis(0.05, "k"), [0.05, 0.05])
    np.testing.assert_allclose(per_axis(None, "k"), [0.0, 0.0])
    with pytest.raises(ValueError, match="filter.common_bias_sigma_px"):
        per_axis([0.1, 0.2, 0.3], "filter.common_bias_sigma_px")
    with pytest.raises(ValueError, match="non-negative"):
        per_axis([0.1, -0.2], "k")


def test_the_auto_common_offsets_are_the_fit_per_image_axis():
    from trn.sim.setup import crater_state_model

    errors = ({"drift_tracks": 10.0, "drift_bias_sigma_px": 0.3, "drift_sigma_pxps": 0.002,
               "drift_white_sigma_px": 0.2, "common_offset_px": 0.02, "common_sigma_px": 0.05, "common_time_s": 80.0,
               "common_offset_x_px": 0.03, "common_offset_y_px": 0.0, "common_sigma_x_px": 0.07,
               "common_sigma_y_px": 0.033, "common_time_x_s": 142.0,
               "common_time_y_s": float("nan")}, None)  # fmt: skip
    kw = {"crater_bias_sigma_px": "auto", "common_offset_sigma_px": "auto", "common_bias_sigma_px": "auto",
          "common_bias_time_s": "auto"}  # fmt: skip
    out = crater_state_model(errors, kw)
    assert out["common_offset_sigma_px"] == [0.03, 0.0] and out["common_bias_sigma_px"] == [0.07, 0.033]
    assert out["common_bias_time_s"] == [142.0, 0.0]  # not measured on v: constant there

"""The detector-error statistics along a track (trn.eval.correlation) recover what they are given."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trn.eval.correlation import autocorrelation, correlation_time, error_statistics, error_tracks, robust_sigma


def _ar1_tracks(rho: float, sigma: float, n_craters: int = 60, n_frames: int = 300, seed: int = 0) -> pd.DataFrame:
    rng = np.random.default_rng(seed)
    e = np.zeros((n_craters, n_frames, 2))
    e[:, 0] = rng.normal(0, sigma, (n_craters, 2))
    for k in range(1, n_frames):  # stationary AR(1) of std sigma
        e[:, k] = rho * e[:, k - 1] + rng.normal(0, sigma * np.sqrt(1 - rho**2), (n_craters, 2))
    crater, frame = np.meshgrid(np.arange(n_craters), np.arange(n_frames), indexing="ij")
    return pd.DataFrame({"frame": frame.ravel(), "crater": crater.ravel(), "ex": e[..., 0].ravel(),
                         "ey": e[..., 1].ravel(), "a": 6.0})  # fmt: skip


@pytest.mark.parametrize("tau", [3.0, 12.0])
def test_ar1_correlation_time_and_sigma_are_recovered(tau):
    rho = np.exp(-1.0 / tau)
    tracks = _ar1_tracks(rho, 0.5)
    acf = autocorrelation(tracks, max_lag=40)
    assert acf["rho"].iloc[0] == pytest.approx(1.0)
    assert acf.loc[acf["lag"] == 1, "rho"].iloc[0] == pytest.approx(rho, abs=0.03)
    assert correlation_time(acf) == pytest.approx(tau, rel=0.15)
    stats = error_statistics(tracks, acf)
    assert stats["error_sigma_robust_px"] == pytest.approx(0.5, rel=0.05)


def test_white_errors_have_no_correlation_time_and_outliers_do_not_move_the_robust_sigma():
    tracks = _ar1_tracks(0.0, 0.4)
    acf = autocorrelation(tracks, max_lag=5)
    assert correlation_time(acf) == 0.0
    e = np.random.default_rng(1).normal(0, 0.4, 20000)
    e[:1000] = 4.0  # 5 % gross errors
    assert robust_sigma(e) == pytest.approx(0.4, rel=0.1)
    assert np.std(e) > 0.9


def test_error_tracks_pair_each_true_crater_with_its_nearest_detection_in_the_gate():
    truth = [{"catalog_row": np.array([7, 9]), "x": np.array([10.0, 50.0]), "y": np.array([10.0, 50.0]),
              "a": np.array([5.0, 6.0])}]  # fmt: skip
    det = [{"x": np.array([10.5, 58.0]), "y": np.array([9.0, 50.0])}]
    t = error_tracks(det, truth, gate_px=5.0)
    assert list(t["crater"]) == [7]  # crater 9's nearest detection is 8 px off: outside the gate
    assert t["ex"].iloc[0] == pytest.approx(0.5) and t["ey"].iloc[0] == pytest.approx(-1.0)


def test_drift_fit_recovers_each_craters_bias_drift_and_white_rest():
    """Each crater's error: a bias (0.3 px), a drift (0.005 px/s) and white noise (0.2 px); 400 tracks of 40-80
    frames. The fit recovers the three, and the bias at each track's first frame (the filter's prior)."""
    from trn.eval.correlation import drift_fit

    rng = np.random.default_rng(4)
    rows = []
    for c in range(400):
        n = int(rng.integers(40, 81))
        k = np.arange(n)
        b, d = rng.normal(0, 0.3, 2), rng.normal(0, 0.005, 2)
        e = b + d * k[:, None] + rng.normal(0, 0.2, (n, 2))
        rows.append(pd.DataFrame({"frame": k + 1000 * c, "crater": c, "ex": e[:, 0], "ey": e[:, 1], "a": 6.0}))
    fit = drift_fit(pd.concat(rows, ignore_index=True), gate_px=5.0)
    assert fit["drift_bias_sigma_px"] == pytest.approx(0.3, rel=0.1)
    assert fit["drift_sigma_pxps"] == pytest.approx(0.005, rel=0.1)
    assert fit["drift_white_sigma_px"] == pytest.approx(0.2, rel=0.1)
    assert fit["drift_white_memory"] == pytest.approx(1.0, abs=0.1)
    assert fit["drift_tracks"] == 400


def test_drift_fit_finds_the_drift_the_craters_of_a_truth_share():
    """40 truths, each with a drift every one of its craters shares (0.002 px/s: N(0, sigma) per truth) on top
    of the craters' own (0.005 px/s): the common part's sigma is recovered, and the craters' own is not
    inflated by it."""
    from trn.eval.correlation import drift_fit

    rng = np.random.default_rng(6)
    rows = []
    for r in range(40):
        shared = rng.normal(0, 0.002, 2)
        for c in range(60):
            n = int(rng.integers(40, 81))
            k = np.arange(n)
            b, d = rng.normal(0, 0.3, 2), rng.normal(0, 0.005, 2) + shared
            e = b + d * k[:, None] + rng.normal(0, 0.2, (n, 2))
            rows.append(pd.DataFrame({"realization": r, "frame": k + 100 * c, "crater": c, "ex": e[:, 0],
                                      "ey": e[:, 1], "a": 6.0}))  # fmt: skip
    fit = drift_fit(pd.concat(rows, ignore_index=True), gate_px=5.0)
    assert fit["drift_common_sigma_pxps"] == pytest.approx(0.002, rel=0.25)
    assert fit["drift_sigma_pxps"] == pytest.approx(0.005, rel=0.1)  # the craters' own, the shared part apart


def test_drift_fit_of_white_errors_finds_no_bias_and_no_drift():
    from trn.eval.correlation import drift_fit

    fit = drift_fit(_ar1_tracks(0.0, 0.4), gate_px=5.0)
    assert fit["drift_bias_sigma_px"] < 0.03 and fit["drift_sigma_pxps"] < 5e-4
    assert fit["drift_white_sigma_px"] == pytest.approx(0.4, rel=0.05)


def test_common_mode_fit_finds_the_offset_shared_by_every_crater_of_a_frame():
    """Craters (bias 0.3 px, white 0.2 px) cross 500-frame tracks 60 frames at a time, 20 in view; every
    frame's errors also share a Gauss-Markov offset (0.05 px, tau 300 s) that the craters' own biases, at lags
    beyond their tracks, cannot imitate. 40 truths."""
    from trn.eval.correlation import common_mode_fit

    rng = np.random.default_rng(5)
    rows, n_frames = [], 500
    for r in range(40):
        g = np.zeros((n_frames, 2))
        g[0] = rng.normal(0, 0.05, 2)
        phi = np.exp(-1.0 / 300.0)
        for k in range(1, n_frames):
            g[k] = phi * g[k - 1] + rng.normal(0, 0.05 * np.sqrt(1 - phi**2), 2)
        for c in range(n_frames // 3):  # a crater enters every 3 frames and stays 60
            start = 3 * c
            k = np.arange(start, min(start + 60, n_frames))
            e = rng.normal(0, 0.3, 2) + g[k] + rng.normal(0, 0.2, (len(k), 2))
            rows.append(pd.DataFrame({"realization": r, "frame": k, "crater": c, "ex": e[:, 0], "ey": e[:, 1]}))
    tracks = pd.concat(rows, ignore_index=True)
    fit = common_mode_fit(tracks, gate_px=5.0)
    assert fit["common_cov_lag0"] == pytest.approx(0.05**2, rel=0.3)  # the craters' own biases do not count
    assert np.hypot(fit["common_offset_px"], fit["common_sigma_px"]) == pytest.approx(0.05, rel=0.2)
    assert fit["common_sigma_px"] > fit["common_offset_px"] and 100.0 < fit["common_time_s"] < 1000.0
    shifted = common_mode_fit(tracks.assign(ex=tracks["ex"] + 0.08), gate_px=5.0)  # + a fixed offset (the sun's)
    held = shifted["common_offset_px"] ** 2 + shifted["common_sigma_px"] ** 2  # per axis: half of 0.08^2 + 0.05^2
    assert held == pytest.approx(0.05**2 + 0.08**2 / 2, rel=0.2)
    assert shifted["common_cov_lag240"] > fit["common_cov_lag240"] + 0.002  # + 0.08^2 / 2 at every lag
    none = common_mode_fit(_ar1_tracks(0.0, 0.4).assign(realization=0), gate_px=5.0)
    assert np.hypot(none["common_offset_px"], none["common_sigma_px"]) < 0.03


def test_common_mode_fit_per_image_axis_recovers_each_axis_own_offset():
    """The shading shift along the sun (x: 0.08 px, tau 300 s) and across it (y: 0.03 px, tau 20 s): each axis's
    fit finds its own sigma and time, the pooled fit their mean covariance."""
    from trn.eval.correlation import common_mode_fit

    rng = np.random.default_rng(6)
    rows, n_frames = [], 500
    sigma, tau = np.array([0.08, 0.03]), np.array([300.0, 20.0])
    phi = np.exp(-1.0 / tau)
    for r in range(40):
        g = np.zeros((n_frames, 2))
        g[0] = rng.normal(0, sigma)
        for k in range(1, n_frames):
            g[k] = phi * g[k - 1] + rng.normal(0, sigma * np.sqrt(1 - phi**2))
        for c in range(n_frames // 3):
            k = np.arange(3 * c, min(3 * c + 60, n_frames))
            e = rng.normal(0, 0.3, 2) + g[k] + rng.normal(0, 0.2, (len(k), 2))
            rows.append(pd.DataFrame({"realization": r, "frame": k, "crater": c, "ex": e[:, 0], "ey": e[:, 1]}))
    fit = common_mode_fit(pd.concat(rows, ignore_index=True), gate_px=5.0)
    assert np.hypot(fit["common_offset_x_px"], fit["common_sigma_x_px"]) == pytest.approx(0.08, rel=0.2)
    assert np.hypot(fit["common_offset_y_px"], fit["common_sigma_y_px"]) == pytest.approx(0.03, rel=0.25)
    assert fit["common_time_x_s"] > 100.0 and fit["common_time_y_s"] < 60.0
    pooled = fit["common_offset_px"] ** 2 + fit["common_sigma_px"] ** 2
    assert pooled == pytest.approx((0.08**2 + 0.03**2) / 2, rel=0.2)


def test_autocorrelation_by_search_equals_the_join_on_tracks_with_gaps():
    from trn.eval.correlation import _autocorrelation_merge, autocorrelation

    rng = np.random.default_rng(4)
    rows = []
    for realization in range(3):
        for crater in range(40):
            frames = np.sort(rng.choice(200, size=rng.integers(1, 60), replace=False))  # gaps of any length
            n = len(frames)
            rows.append(pd.DataFrame({"realization": realization, "crater": crater, "frame": frames,
                                      "ex": rng.normal(0.3, 0.4, n), "ey": rng.normal(size=n)}))  # fmt: skip
    table = pd.concat(rows, ignore_index=True).sample(frac=1.0, random_state=1)  # any row order
    keys = ("realization", "crater")
    fast = autocorrelation(table, 25, track_key=keys)
    slow = _autocorrelation_merge(table, 25, list(keys))
    assert (fast["pairs"].to_numpy() == slow["pairs"].to_numpy()).all() and fast["pairs"].iloc[5] > 0
    np.testing.assert_allclose(fast["rho"].to_numpy(), slow["rho"].to_numpy(), rtol=1e-12)
    # a track seen twice in one frame: the join's own answer (its cross products)
    dup = pd.concat([table, table.iloc[:1]], ignore_index=True)
    np.testing.assert_allclose(autocorrelation(dup, 5, track_key=keys)["rho"],
                               _autocorrelation_merge(dup, 5, list(keys))["rho"], rtol=1e-12)  # fmt: skip


def test_along_sources_fits_only_the_craters_the_filter_can_use():
    """Two kinds of crater along every truth: small ones (8 px across, under the filter's 10 px) with white
    0.1 px errors and large ones (20 px) with white 0.4 px. Fitted over the usable craters alone, the white rest
    is the large ones' 0.4; over all, it would be pulled toward 0.1. The bound's craters (`true_detections`)
    leave the small ones out as well."""
    from trn.eval.correlation import along_sources
    from trn.sim.sources import CnnSource

    rng = np.random.default_rng(8)
    sources = []
    for _truth in range(2):
        truth, frames = [], []
        for _k in range(60):
            x, y = rng.uniform(30, 220, 40), rng.uniform(30, 220, 40)
            a = np.r_[np.full(20, 4.0), np.full(20, 10.0)]
            sigma = np.r_[np.full(20, 0.1), np.full(20, 0.4)]
            truth.append({"catalog_row": np.arange(40), "x": x, "y": y, "a": a})
            frames.append({"x": x + rng.normal(0, sigma), "y": y + rng.normal(0, sigma)})
        src = CnnSource(min_diameter_px=10.0)
        src.prepare(truth, frames)
        sources.append(src)
    usable, _ = along_sources(sources, 1.0, min_diameter_px=10.0)
    every, _ = along_sources(sources, 1.0)
    assert usable["drift_white_sigma_px"] == pytest.approx(0.4, rel=0.1)
    assert every["drift_white_sigma_px"] < 0.33
    assert usable["error_matches"] == pytest.approx(0.5 * every["error_matches"])
    assert set(sources[0].true_detections(0)["catalog_row"]) == set(range(20, 40))


def test_along_sources_with_a_matcher_fits_the_fixes_it_takes_at_the_truth():
    """The quadrant spread takes the crater nearest each of its four anchors: give those 0.2 px of white error
    and every other crater 0.6 px. Fitted on the matcher's fixes, the white rest is 0.2 px; on every detected
    crater it would be near 0.55."""
    from trn.eval.correlation import along_sources
    from trn.match.quadrant import QuadrantMatcher
    from trn.sim.sources import CnnSource

    rng = np.random.default_rng(9)
    matcher = QuadrantMatcher(tau_px=3.0, width=256, height=256)
    near = np.array([[64.0, 64.0], [191.0, 64.0], [64.0, 191.0], [191.0, 191.0]])  # the anchors
    sources = []
    for _truth in range(2):
        truth, frames = [], []
        for _k in range(80):
            far = rng.uniform(20, 236, (20, 2))
            far = far[np.min(np.linalg.norm(far[:, None] - near[None], axis=2), axis=1) > 30]
            p = np.vstack([near + rng.uniform(-2, 2, (4, 2)), far])
            sigma = np.r_[np.full(4, 0.2), np.full(len(far), 0.6)]
            truth.append({"catalog_row": np.arange(len(p)), "x": p[:, 0], "y": p[:, 1], "a": np.full(len(p), 8.0)})
            frames.append({"x": p[:, 0] + rng.normal(0, sigma), "y": p[:, 1] + rng.normal(0, sigma),
                           "a": np.full(len(p), 8.0)})  # fmt: skip
        src = CnnSource(min_diameter_px=10.0)
        src.prepare(truth, frames)
        sources.append(src)
    fixes, _ = along_sources(sources, 1.0, min_diameter_px=10.0, matcher=matcher)
    every, _ = along_sources(sources, 1.0, min_diameter_px=10.0)
    assert fixes["drift_white_sigma_px"] == pytest.approx(0.2, rel=0.15)
    assert every["drift_white_sigma_px"] > 0.45
    assert fixes["error_matches"] == 2 * 80 * 4


def test_a_misspelt_fit_population_is_named():
    from trn.sim.sources import CnnSource

    with pytest.raises(ValueError, match="measurement.fit_on='fix'"):
        CnnSource(fit_on="fix")

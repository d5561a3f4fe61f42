"""The Cramer-Rao bound and the measurement-error model: the bound equals the Kalman filter's P on a
linear-Gaussian model, a filter on its own model is consistent, AR(1) parameters are recovered."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from trn.eval.metrics import ar1_fit
from trn.nav.ekf import nees, predict, update
from trn.nav.measurements import decorrelation_factor
from trn.nav.pcrb import pcrb
from trn.sim.summary import nees_band


def _linear_model(n=60, dim=4, seed=0, with_q=True):
    """A time-varying linear-Gaussian system: F_k, Q (or none), measurements H_k (2 rows; none every 7th
    frame), R."""
    rng = np.random.default_rng(seed)
    F = np.eye(dim) + 0.1 * rng.normal(size=(n - 1, dim, dim))
    A = rng.normal(size=(dim, dim))
    Q = 0.01 * A @ A.T + 1e-3 * np.eye(dim) if with_q else None
    H = rng.normal(size=(n, 2, dim))
    H[::7] = 0.0
    R = np.diag([0.5, 2.0])
    P0 = np.diag(rng.uniform(1, 10, dim))
    return F, Q, H, R, P0


@pytest.mark.parametrize("with_q", [True, False])
def test_bound_equals_the_kalman_filter_covariance_on_a_linear_gaussian_model(with_q):
    F, Q, H, R, P0 = _linear_model(with_q=with_q)
    info = np.einsum("kai,ab,kbj->kij", H, np.linalg.inv(R), H)
    B = pcrb(P0, F, info, Q)
    x, P = np.zeros(len(P0)), P0
    for k in range(len(H)):
        if k:
            x, P = predict(x, P, lambda s, k=k: F[k - 1] @ s, F[k - 1], Q if with_q else np.zeros_like(P))
        if H[k].any():
            x, P, _ = update(x, P, np.zeros(2), H[k] @ x, H[k], R)
        np.testing.assert_allclose(B[k], P, rtol=1e-8, atol=1e-12)
    assert np.trace(B[-1]) < np.trace(P0) / 10  # the measurements did something


def test_bound_refuses_transitions_that_do_not_fit_the_frames():
    F, Q, H, R, P0 = _linear_model(n=10)
    with pytest.raises(ValueError, match="9 transitions for 8 frames"):
        pcrb(P0, F, np.zeros((8, 4, 4)), Q)


def test_nees_of_a_kalman_filter_on_its_own_simulated_model_lies_in_its_band():
    F, Q, H, R, P0 = _linear_model(n=80, seed=1)
    n_trials, rng = 100, np.random.default_rng(7)
    L0, LQ, LR = np.linalg.cholesky(P0), np.linalg.cholesky(Q), np.linalg.cholesky(R)
    out = np.empty((n_trials, len(H)))
    for i in range(n_trials):
        xt = L0 @ rng.normal(size=4)
        x, P = np.zeros(4), P0
        for k in range(len(H)):
            if k:
                xt = F[k - 1] @ xt + LQ @ rng.normal(size=4)
                x, P = predict(x, P, lambda s, k=k: F[k - 1] @ s, F[k - 1], Q)
            if H[k].any():
                z = H[k] @ xt + LR @ rng.normal(size=2)
                x, P, _ = update(x, P, z, H[k] @ x, H[k], R)
            out[i, k] = nees(x, P, xt)
    lo, hi = nees_band(n_trials, dof=4)
    mean = out.mean(axis=0)
    inside = ((mean >= lo) & (mean <= hi)).mean()
    assert inside >= 0.85, f"mean NEES inside its band on {inside:.0%} of frames"
    assert 3.6 < mean.mean() < 4.4


def _ar1_tracks(rho, sigma, n_tracks=300, length=80, seed=0):
    """AR(1) errors of stationary std sigma along tracks, with one gap per track (a missed frame)."""
    rng = np.random.default_rng(seed)
    rows = []
    for t in range(n_tracks):
        e = np.empty(length)
        e[0] = rng.normal(0, sigma)
        for k in range(1, length):
            e[k] = rho * e[k - 1] + rng.normal(0, sigma * np.sqrt(1 - rho**2))
        frames = np.arange(length) + 1000 * t
        keep = np.arange(length) != rng.integers(1, length - 1)
        rows.append(pd.DataFrame({"catalog_row": t, "frame": frames[keep], "dx": e[keep]}))
    return pd.concat(rows, ignore_index=True).sample(frac=1.0, random_state=1)  # order must not matter


@pytest.mark.parametrize("rho", [0.0, 0.6, 0.95])
def test_ar1_parameters_are_recovered_from_synthetic_errors(rho):
    fit = ar1_fit(_ar1_tracks(rho, 0.45), dt=2.0)
    assert fit["rho"] == pytest.approx(rho, abs=0.02)
    assert fit["sigma"] == pytest.approx(0.45, rel=0.05 if rho < 0.9 else 0.1)
    if rho > 0:
        assert fit["tau_s"] == pytest.approx(-2.0 / np.log(rho), rel=0.15)
    assert fit["pairs"] == 300 * 77  # 79 kept per track, and the gap breaks one more pair


def test_ar1_fit_names_a_missing_column():
    with pytest.raises(KeyError, match="'dy'"):
        ar1_fit(_ar1_tracks(0.5, 1.0, n_tracks=3), value="dy")


def test_decorrelation_factor():
    assert decorrelation_factor(0.0) == 1.0
    assert decorrelation_factor(0.8) == pytest.approx(9.0)
    assert decorrelation_factor(0.8, 1e6) == pytest.approx(9.0, rel=1e-4)  # a long track: the stationary factor
    assert decorrelation_factor(0.999999, 40) == pytest.approx(40.0, rel=1e-3)  # a bias: at most the track length
    # the variance of the mean of 40 AR(1) samples, by simulation
    rng = np.random.default_rng(0)
    e = np.zeros((20000, 40))
    e[:, 0] = rng.normal(size=20000)
    for k in range(1, 40):
        e[:, k] = 0.9 * e[:, k - 1] + np.sqrt(1 - 0.81) * rng.normal(size=20000)
    assert e.mean(axis=1).var() * 40 == pytest.approx(decorrelation_factor(0.9, 40), rel=0.05)
    with pytest.raises(ValueError, match="rho=1.0"):
        decorrelation_factor(1.0)


def _steady_bound(n: int):
    """The simulated system's bound along a true orbit of n frames, as a function of the bound's options:
    (steady-state 3D position bound over the last 20 frames, the bound covariances)."""
    from tests.test_nav import _monte_carlo
    from trn.nav import dynamics
    from trn.sim.bound import simulated_system_bound

    truth = dynamics.truth_orbit(n=n, inclination_deg=85.0, raan_deg=165.0)
    mc = _monte_carlo(sigma_px=0.5, truth=truth)
    Phi = dynamics.truth_transition(mc.x_true, 1.0)

    def steady(**kw):
        B = simulated_system_bound(mc, 0.5, dynamics.OMEGA_MOON, transitions=Phi, **kw)
        return float(np.sqrt(np.trace(B[-20:, 3:, 3:], axis1=1, axis2=2)).mean()), B

    return steady


def test_a_common_gauss_markov_bias_raises_the_bound_and_vanishes_with_its_sigma():
    bound = _steady_bound(80)

    def steady_pos(**kw):
        return bound(**kw)[0]

    white = steady_pos()
    assert steady_pos(bias_sigma_px=1e-4, bias_time_s=30.0) == pytest.approx(white, rel=1e-3)
    small, large = steady_pos(bias_sigma_px=0.2, bias_time_s=30.0), steady_pos(bias_sigma_px=0.5, bias_time_s=30.0)
    assert white * 1.05 < small < large
    assert steady_pos(bias_sigma_px=0.5) > large  # a constant bias is never averaged out
    # R inflated by (1 + rho) / (1 - rho) = 9: the bound rises by up to 3x (less: the prior and altimeter stay)
    assert 1.5 * white < steady_pos(rho=0.8) <= 3.0 * white * (1 + 1e-9)


def test_an_unknown_acceleration_raises_the_bound_vanishes_with_its_sigma_and_stacks_with_a_bias():
    steady = _steady_bound(120)
    white, B0 = steady()
    tiny, _ = steady(acceleration_sigma=1e-9, acceleration_time_s=300.0)
    assert tiny == pytest.approx(white, rel=1e-4)
    small, Bs = steady(acceleration_sigma=1e-4, acceleration_time_s=300.0)
    large, Bl = steady(acceleration_sigma=1e-3, acceleration_time_s=300.0)
    assert white * 1.005 < small < large
    # a bound with more unknowns is larger in every direction (the difference is positive semi-definite)
    assert np.linalg.eigvalsh(Bl[-1] - B0[-1]).min() > -1e-9 * np.abs(B0[-1]).max()
    # a near-constant acceleration moves the position more than a fast-varying one of the same sigma (which
    # averages out over a step's motion): the harder unknown
    fast, _ = steady(acceleration_sigma=1e-4, acceleration_time_s=10.0)
    assert white < fast < small
    both, _ = steady(acceleration_sigma=1e-4, acceleration_time_s=300.0, bias_sigma_px=0.3, bias_time_s=30.0)
    bias, _ = steady(bias_sigma_px=0.3, bias_time_s=30.0)
    assert both > max(small, bias)


def test_bounds_of_several_truths_pool_as_their_trials_rms_does():
    from trn.sim.summary import bound_curves, pooled_bound_curves

    rng = np.random.default_rng(3)
    B = [np.einsum("nij,nkj->nik", A, A) for A in rng.normal(size=(3, 10, 6, 6))]
    x = np.tile(np.r_[0.0, 1600.0, 0.0, 1837e3, 0.0, 0.0], (10, 1))
    curves = [bound_curves(b, x) for b in B]
    pooled = pooled_bound_curves(curves)
    assert pooled_bound_curves(curves[:1]).equals(curves[0])
    expected = np.sqrt(np.mean([np.trace(b[:, 3:, 3:], axis1=1, axis2=2) for b in B], axis=0))
    np.testing.assert_allclose(pooled["pcrb_pos"], expected)
    assert (pooled["pcrb_vel"] <= np.max([c["pcrb_vel"] for c in curves], axis=0) + 1e-12).all()

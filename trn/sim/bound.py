"""The Cramer-Rao bound of the simulated navigation system (`trn.nav.pcrb` on this system's F, Q, I).

What it assumes, exactly:

- dynamics: the truth's own -- point-mass gravity and the frame's rotation, integrated along the true
  trajectory (`dynamics.truth_transition`), with no process noise (Q = 0: the truth has none). It does
  not use the filter's motion model or the filter's Q;
- prior: Gaussian with the Monte Carlo's initial covariance P0 (for the `fixed` 5 km error in a random
  direction, its covariance: the prior itself is not Gaussian, so the first frames' bound is approximate);
- craters: each frame, the craters the source reports at the truth (`source.true_detections`) that the
  filter would also predict from the truth -- correctly associated, no false alarms -- with their
  pixel-centre Jacobians at the true state; a simulated source's miss rate scales the expected
  information by the detection probability;
- pixel errors: `white` -- independent N(0, sigma_px^2) per axis, per crater and per frame;
  `correlated` -- the same sigma, but each crater's error an AR(1) sequence from frame to frame with
  coefficient rho, approximated by R inflated by the decorrelation factor (1 + rho) / (1 - rho) (the
  information that a long run of AR(1) errors gives on a slowly varying state, relative to white errors;
  no consider or bias states). rho = exp(-dt / tau) for a correlation time tau;
- or, with `bias_sigma_px`, white errors plus an image-plane bias common to every crater of a frame (the
  same illumination, the same detector) that is first-order Gauss-Markov with correlation time
  `bias_time_s` (None: constant): two bias states appended to [v, r], F = exp(-dt / tau) for them,
  Q = sigma_b^2 (1 - F^2), prior sigma_b^2; the bound is the [v, r] block;
- or (`crater_state_bound`), the error model the simulated system has: each crater's error its own bias
  (at its first frame in view: the detector's, plus its catalog position error) that drifts at its own
  constant rate while it crosses the image, plus a white rest; the camera misalignment a constant
  image-plane offset common to every crater, and its turn about the boresight. States per crater in view
  (added when it enters, marginalised when it leaves) and the common ones, the covariance recursion of that
  linear system along the truth -- for a linear-Gaussian system the posterior covariance is the bound;
- or, with `acceleration_sigma`, the truth's field beyond what the estimator knows as an unknown
  acceleration: three first-order Gauss-Markov states (the sigma and correlation time fitted over the
  planned arcs, `trn.sim.setup.acceleration_model`), prior and process noise from them. Where the truths
  spread over a region, that acceleration differs from truth to truth, and this is the bound of an
  estimator that knows the field only to the filter's degree; the `pcrb` above is that of one that knows
  it all;
- altimeter: |r| - R with independent N(0, sigma_alt^2), when the Monte Carlo has one.
"""

from __future__ import annotations

import numpy as np

from trn.nav import dynamics
from trn.nav.measurements import altitude_H, decorrelation_factor
from trn.nav.pcrb import pcrb


def crater_information(mc, sigma_px: float, r_inflation: float = 1.0, bias_states: bool = False) -> np.ndarray:
    """H' R^-1 H per frame (N, 6, 6) -- (N, 8, 8) with `bias_states`, whose two extra columns of H add a
    common image-plane bias to every crater -- for the craters in view at the truth,
    R = sigma_px^2 r_inflation I, plus the altimeter's."""
    nav, source, x_true = mc.navigator, mc.source, mc.x_true
    p_detect = float(getattr(source, "detection_probability", 1.0))
    dim = 8 if bias_states else 6
    out = np.zeros((len(x_true), dim, dim))
    for k, x in enumerate(x_true):
        seen = source.true_detections(k)["catalog_row"]
        pred = nav.predicted_craters(x, mc.C[k])["catalog_row"]
        rows = np.intersect1d(seen, pred)
        if len(rows):
            H = nav.model.H(x, nav.index.unit[rows] * nav.index.radius, mc.C[k])
            if bias_states:
                H = np.hstack([H, np.tile(np.eye(2), (len(rows), 1))])
            out[k] += H.T @ H * (p_detect / (sigma_px**2 * r_inflation))
        if mc.altimeter_sigma_m:
            Ha = altitude_H(x)
            out[k, :6, :6] += Ha.T @ Ha / mc.altimeter_sigma_m**2
    return out


def simulated_system_bound(mc, sigma_px: float, omega: float, rho: float = 0.0, mu: float | None = None,
                           track_frames: float | None = None,
                           transitions: np.ndarray | None = None, bias_sigma_px: float = 0.0,
                           bias_time_s: float | None = None, acceleration_sigma: float | np.ndarray = 0.0,
                           acceleration_time_s: float | None = None,
                           acceleration_axes: str = "fixed") -> np.ndarray:  # fmt: skip
    """Bound covariances (N, 6, 6) of the Monte Carlo `mc` (see the module docstring for the assumptions):
    `rho` = 0 for white pixel errors, the AR(1) coefficient for the R-inflated correlated version;
    `bias_sigma_px` > 0 adds the Gauss-Markov common bias (correlation time `bias_time_s`, None: constant);
    `acceleration_sigma` > 0 adds an unknown acceleration (m/s^2 per axis), first-order Gauss-Markov of
    correlation time `acceleration_time_s` -- the field beyond what the estimator knows, as a random process
    over the truths (three states feeding [v, r] as the filter's own do: held over a step); three sigmas with
    `acceleration_axes='local'`: along the truth's up, along-track and cross-track axes, as the filter's.
    `omega`: the truth's frame rotation rate (0 for an inertial truth); `transitions`: the truth's, if
    already computed."""
    dt = float(np.median(np.diff(mc.t))) if len(mc.t) > 1 else 1.0
    if transitions is None:
        transitions = dynamics.truth_transition(mc.x_true, dt, mc.navigator.mu if mu is None else mu, omega)
    P0 = mc.initial.P0()
    sigma_a = np.broadcast_to(np.asarray(acceleration_sigma, dtype=float), (3,))
    if not bias_sigma_px and not sigma_a.any():
        return pcrb(P0, transitions, crater_information(mc, sigma_px, decorrelation_factor(rho, track_frames)), Q=None)
    n, nb, na = len(transitions), 2 if bias_sigma_px else 0, 3 if sigma_a.any() else 0
    dim = 6 + nb + na
    F = np.zeros((n, dim, dim))
    F[:, :6, :6] = transitions
    Q, P0_aug, info = np.zeros((n, dim, dim)), np.zeros((dim, dim)), np.zeros((len(mc.x_true), dim, dim))
    P0_aug[:6, :6] = P0
    if nb:
        phi = dynamics.markov_phi(dt, bias_time_s)
        F[:, 6:8, 6:8] = phi * np.eye(2)
        Q[:, 6:8, 6:8] = bias_sigma_px**2 * (1.0 - phi**2) * np.eye(2)
        P0_aug[6:8, 6:8] = bias_sigma_px**2 * np.eye(2)
        info[:, :8, :8] = crater_information(mc, sigma_px, decorrelation_factor(rho), bias_states=True)
    else:
        info[:, :6, :6] = crater_information(mc, sigma_px, decorrelation_factor(rho, track_frames))
    if na:
        a = slice(6 + nb, dim)
        phi = dynamics.markov_phi(dt, acceleration_time_s)
        F[:, :3, a], F[:, 3:6, a] = dt * np.eye(3), 0.5 * dt * dt * np.eye(3)
        F[:, a, a] = phi * np.eye(3)
        if acceleration_axes == "local":  # the truth's local axes, frame by frame
            Sigma = np.stack([dynamics.local_acceleration_covariance(x, sigma_a) for x in mc.x_true])
        else:
            Sigma = np.broadcast_to(np.diag(sigma_a**2), (len(mc.x_true), 3, 3))
        Q[:, a, a] = (1.0 - phi**2) * Sigma[:n]
        P0_aug[a, a] = Sigma[0]
    return pcrb(P0_aug, F, info, Q)[:, :6, :6]


def crater_state_bound(mc, white_sigma_px: float, bias_sigma_px: float, drift_sigma_pxps: float = 0.0,
                       landmark_sigma_m: float = 0.0, common_sigma_px=0.0, shading_sigma_px=0.0,
                       shading_time_s=None, transitions: np.ndarray | None = None,
                       omega: float = 0.0, mu: float | None = None, common_drift_sigma_pxps: float = 0.0,
                       rotation_sigma_rad: float = 0.0, scale_sigma: float = 0.0) -> np.ndarray:  # fmt: skip
    """Bound covariances (N, 6, 6) with per-crater biases and drifts, catalog errors, a constant common
    pointing offset and a Gauss-Markov common detector offset (`shading_*`: the same sun moves every centre of
    a frame alike) and a drift every crater's bias shares (`common_drift_sigma_pxps`), and the camera's constant
    turn about its boresight (`rotation_sigma_rad`: the misalignment's third axis) and its scale error
    (`scale_sigma`: the focal length's or pixel scale's, relative) -- the module docstring's
    last model -- along truth 0 of `mc`. The common offsets' sigmas and time: one number or one per image axis
    (a time of None or 0: constant)."""
    nav, source, x_true = mc.navigator, mc.source, mc.x_true
    dt = float(np.median(np.diff(mc.t))) if len(mc.t) > 1 else 1.0
    if transitions is None:
        transitions = dynamics.truth_transition(x_true, dt, nav.mu if mu is None else mu, omega)
    per = 4 if drift_sigma_pxps else 2  # bias (u, v), drift (u, v)
    base = 14  # [v, r], the common pointing offset, the common detector offset, the common drift, the turn, the scale
    phi_g = np.broadcast_to(dynamics.markov_phi(dt, shading_time_s), 2)
    common, shading = (np.broadcast_to(np.asarray(v, float), 2) for v in (common_sigma_px, shading_sigma_px))
    P = np.zeros((base, base))
    P[:6, :6] = mc.initial.P0()
    P[6:8, 6:8] = np.diag(common**2)
    P[8:10, 8:10] = np.diag(shading**2)
    P[10:12, 10:12] = common_drift_sigma_pxps**2 * np.eye(2)
    P[12, 12] = rotation_sigma_rad**2
    P[13, 13] = scale_sigma**2
    rows = np.zeros(0, dtype=np.int64)
    p_detect = float(getattr(source, "detection_probability", 1.0))
    out = np.empty((len(x_true), 6, 6))
    for k, x in enumerate(x_true):
        seen = source.true_detections(k)["catalog_row"]
        pred = nav.predicted_craters(x, mc.C[k])["catalog_row"]
        here = np.intersect1d(seen, pred)
        gone = ~np.isin(rows, here)  # craters out of view: marginalised
        keep = np.concatenate([np.ones(base, bool), np.repeat(~gone, per)])
        P, rows = P[np.ix_(keep, keep)], rows[~gone]
        new = here[~np.isin(here, rows)]
        if len(new):
            landmarks = nav.index.unit[new] * nav.index.radius
            b2 = (
                bias_sigma_px**2
                + (landmark_sigma_m * nav.camera.pixels_per_metre(nav.model.pose(x[3:6], mc.C[k]), landmarks)) ** 2
            )
            prior = np.stack([b2, b2, *([np.full(len(new), drift_sigma_pxps**2)] * (per - 2))], axis=1)
            n0 = len(P)
            P_new = np.zeros((n0 + per * len(new),) * 2)
            P_new[:n0, :n0] = P
            P_new[n0:, n0:] = np.diag(prior.reshape(-1))
            P, rows = P_new, np.concatenate([rows, new])
        if len(here):
            where = {int(r): i for i, r in enumerate(rows)}
            cols = base + per * np.array([where[int(r)] for r in here])
            H = np.zeros((2 * len(here), len(P)))
            H[:, :6] = nav.model.H(x, nav.index.unit[here] * nav.index.radius, mc.C[k])[:, :6]
            H[:, 6:10] = np.tile(np.hstack([np.eye(2), np.eye(2)]), (len(here), 1))
            if rotation_sigma_rad or scale_sigma:  # the image turned about its centre, and scaled about it
                rel = nav.model.h(x, nav.index.unit[here] * nav.index.radius, mc.C[k]).reshape(-1, 2)
                rel = rel - np.asarray(nav.camera.center, dtype=float)
                H[:, 12] = np.stack([-rel[:, 1], rel[:, 0]], axis=1).reshape(-1)  # (-(y - c_y), x - c_x)
                H[:, 13] = rel.reshape(-1)  # (x - c_x, y - c_y)
            idx = np.arange(len(here))
            H[2 * idx, cols], H[2 * idx + 1, cols + 1] = 1.0, 1.0
            # a source that misses craters at random: the expected information, i.e. R / p_detect
            P = _covariance_update(P, H, np.eye(len(H)) * white_sigma_px**2 / p_detect)
        if mc.altimeter_sigma_m:
            Ha = np.zeros((1, len(P)))
            Ha[0, :6] = altitude_H(x)[0, :6]
            P = _covariance_update(P, Ha, np.array([[mc.altimeter_sigma_m**2]]))
        out[k] = P[:6, :6]
        if k + 1 < len(x_true):
            F = np.eye(len(P))
            F[:6, :6] = transitions[k]
            F[8:10, 8:10] = np.diag(phi_g)
            b = np.arange(base, len(P), per)
            if per == 4:
                F[b, b + 2] = F[b + 1, b + 3] = dt
            F[b, 10], F[b + 1, 11] = dt, dt
            P = F @ P @ F.T
            P[8:10, 8:10] += np.diag(shading**2 * (1.0 - phi_g**2))
            P = 0.5 * (P + P.T)
    return out


def _covariance_update(P: np.ndarray, H: np.ndarray, R: np.ndarray) -> np.ndarray:
    """P - P H' (H P H' + R)^-1 H P: the posterior covariance of a linear-Gaussian measurement."""
    PHt = P @ H.T
    P = P - PHt @ np.linalg.solve(H @ PHt + R, PHt.T)
    return 0.5 * (P + P.T)

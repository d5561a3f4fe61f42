"""One navigation frame: EKF update from matched craters (and the altimeter), then predict to the next.

The loop the paper describes, in one place: project the catalog from the *predicted* state, associate
detections with it (the matcher), gate residuals in the image plane, update with Joseph's form and
adaptive R, add the altitude fix, propagate.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.stats import chi2

from trn.data.catalog.index import CraterIndex
from trn.geo.cameras import Camera
from trn.geo.constants import GM_MOON, OMEGA_MOON, R_MOON
from trn.match.base import xy
from trn.nav import dynamics
from trn.nav.ekf import is_spd, predict, update
from trn.nav.measurements import CraterMeasurement, altitude_H, altitude_h, decorrelation_factor


@dataclass
class Frame:
    """What the sensors give at one time step."""

    detections: dict | pd.DataFrame  # columns x, y, a (px; a NaN if unknown); `catalog_row`: the true crater
    C: np.ndarray | None = None  # the true attitude, for attitude='known'
    altitude_m: float | None = None  # measured altitude above the reference sphere


@dataclass
class StepInfo:
    matched: int = 0  # pairs from the matcher
    used: int = 0  # after residual gating
    correct: int = -1  # of those used, how many are the right crater (-1: unknown)
    nis: float = np.nan
    r_scale: float = 1.0  # adaptive inflation of R
    rejected_update: bool = False
    regated: bool = False  # the absolute gate refused most pairs; gated against their common residual
    healthy: bool = True  # P still symmetric positive definite and finite


class CraterNavigator:
    """Filter settings and models (config group `filter`). `sigma_px * r_scale` is the per-axis
    measurement standard deviation in R (the paper's mc_1km_500: the characterised sigma, r_scale 2)."""

    def __init__(
        self,
        camera: Camera,
        index: CraterIndex,
        matcher,
        dt: float,
        sigma_px: float = 0.4285,
        r_scale: float = 1.0,
        sigma_acc: float = 3e-3,
        attitude: str = "nadir",
        jacobian: str = "numerical",
        gate_probability: float = 0.9999,
        adaptive_r: bool = True,
        altimeter_sigma_m: float | None = None,
        min_diameter_px: float = 8.0,
        frame_rotation: bool = True,
        integrator: str = "rk4",
        mu: float = GM_MOON,
        radius: float = R_MOON,
        landmark_sigma_m: float = 0.0,
        landmark_track_frames: float | None = None,
        error_correlation_time_s: float | str | None = None,
        error_track_frames: float | None = None,
        consider_biases: bool = False,
        consider_pointing_sigma_m: float = 0.0,
        acceleration_sigma: float | str | None = None,
        acceleration_time_s: float | str = 300.0,
    ):
        self.camera, self.index, self.matcher, self.dt = camera, index, matcher, float(dt)
        self.model = CraterMeasurement(camera, attitude, jacobian)
        self.sigma_r = float(sigma_px) * float(r_scale)
        # Detector errors that persist from frame to frame (AR(1), correlation time tau) carry less information
        # than white ones: R inflated by the variance of the mean of an AR(1) sequence relative to a white one,
        # (1 + rho) / (1 - rho) for long tracks, over at most `error_track_frames` (how long a crater stays in
        # view). The simplest of the models issue 17 names; its evidence: experiments/mc_5km's autocorrelation.
        self.error_correlation_time_s = (
            None if error_correlation_time_s in (None, 0) else float(error_correlation_time_s)
        )
        if self.error_correlation_time_s:
            rho = float(np.exp(-float(dt) / self.error_correlation_time_s))
            self.sigma_r *= float(np.sqrt(decorrelation_factor(rho, error_track_frames)))
        # A fixed camera misalignment offsets every fix by the same ground distance (h e, horizontal): no crater
        # fix can separate it from the position. Not estimated, but stated -- a Schmidt "consider" term added
        # to the covariance the filter reports (per horizontal axis, m). `consider_biases`: the Monte Carlo
        # set-up computes that sigma from its truth model (trn.sim.setup.consider_sigma_m).
        self.consider_biases = bool(consider_biases)
        self.consider_sigma_m = float(consider_pointing_sigma_m or 0.0)
        # The truth's gravity the filter's point mass leaves out varies slowly along the orbit (a field of
        # degree n: wavelengths ~ 2 pi R / n, hundreds of seconds of flight): with `acceleration_sigma`, three
        # more states a_u estimate it as a first-order Gauss-Markov process (dynamic model compensation) of
        # that steady-state sigma (m/s^2) and correlation time; x = [v, r, a_u]. Off: a white Q alone.
        for key, value in (("acceleration_sigma", acceleration_sigma), ("acceleration_time_s", acceleration_time_s)):
            if isinstance(value, str):
                raise ValueError(f"filter.{key}={value!r}: 'auto' is measured by the Monte Carlo set-up "
                                 "(trn.sim.setup.acceleration_model); give a number here")  # fmt: skip
        self.acceleration_sigma = None if not acceleration_sigma else float(acceleration_sigma)
        self.acceleration_time_s = float(acceleration_time_s)
        if self.acceleration_sigma:
            self.Q = dynamics.gauss_markov_noise(self.dt, float(sigma_acc), self.acceleration_sigma,
                                                 self.acceleration_time_s)  # fmt: skip
        else:
            self.Q = dynamics.process_noise(self.dt, float(sigma_acc))
        self.omega = OMEGA_MOON if frame_rotation else 0.0
        if integrator not in dynamics.INTEGRATORS:
            raise ValueError(f"filter.integrator={integrator!r}: expected one of {dynamics.INTEGRATORS}")
        self.integrator = integrator
        self.mu, self.radius = float(mu), float(radius)
        self.gate_probability, self.adaptive = float(gate_probability), bool(adaptive_r)
        self.gate2 = chi2.ppf(self.gate_probability, 2)  # per-crater Mahalanobis gate (2 dof)
        self.alt_sigma = None if altimeter_sigma_m in (None, 0) else float(altimeter_sigma_m)
        self.min_diameter_px = float(min_diameter_px)
        # The catalog's own position error (m, per horizontal axis), projected into R crater by crater. It is
        # the same error every frame the crater is in view: over a track of n frames it carries the
        # information of one frame, so its variance enters R times n (`landmark_track_frames`, measured by
        # the Monte Carlo set-up; the finite-track factor of decorrelation_factor at rho -> 1).
        self.landmark_sigma_m = float(landmark_sigma_m or 0.0)
        self.landmark_inflation = max(1.0, float(landmark_track_frames or 1.0))

    def with_view(self, index: CraterIndex, camera: Camera) -> CraterNavigator:
        """This filter with another catalog and camera model (a Monte Carlo realization's erroneous ones)."""
        out = copy.copy(self)
        out.index, out.camera = index, camera
        out.model = CraterMeasurement(camera, self.model.attitude, self.model.jacobian, self.model.step)
        return out

    @property
    def n_states(self) -> int:
        """6 ([v, r]) or 9 ([v, r, a_u] with the Gauss-Markov acceleration)."""
        return 9 if self.acceleration_sigma else 6

    def initial_state(self, x: np.ndarray) -> np.ndarray:
        """The filter's state from a [v, r] estimate (a_u starts at zero, its mean)."""
        return np.concatenate([x[:6], np.zeros(self.n_states - 6)])

    def initial_covariance(self, P0: np.ndarray) -> np.ndarray:
        """The filter's P from the [v, r] prior covariance (a_u: its steady-state variance)."""
        P = np.zeros((self.n_states, self.n_states))
        P[:6, :6] = P0[:6, :6]
        if self.acceleration_sigma:
            P[6:, 6:] = self.acceleration_sigma**2 * np.eye(3)
        return P

    def reported_covariance(self, x: np.ndarray, P: np.ndarray) -> np.ndarray:
        """P plus the consider covariance of the camera misalignment's ground offset b: horizontal, fixed in
        the orbit's frame, so it moves the estimate along a trajectory offset by b(t) and its velocity by
        db/dt = w x b (w = r x v / |r|^2, the position's turn rate) -- the state's sensitivity to b,
        S = [w x (I - u u'); I - u u'], times sigma^2 S S'."""
        if not self.consider_sigma_m:
            return P
        r, v = x[3:6], x[:3]
        up = r / np.linalg.norm(r)
        horizontal = np.eye(3) - np.outer(up, up)
        w = np.cross(r, v) / float(r @ r)
        S = np.vstack([np.cross(w, horizontal.T).T, horizontal])  # column j: the offset along axis j projected
        out = P.copy()
        out[:6, :6] += self.consider_sigma_m**2 * (S @ S.T)
        return out

    def measurement_variance(self, landmarks: np.ndarray, C: np.ndarray | None, x: np.ndarray) -> np.ndarray:
        """Per-crater pixel variance (m,): the detector's sigma_r^2 plus the catalog position error seen at
        the camera's scale."""
        r2 = np.full(len(landmarks), self.sigma_r**2)
        if self.landmark_sigma_m:
            ppm = self.camera.pixels_per_metre(self.model.pose(x[3:6], C), landmarks)
            r2 = r2 + self.landmark_inflation * (self.landmark_sigma_m * ppm) ** 2
        return r2

    # -- models as callables -------------------------------------------------------------------------
    def f(self, x: np.ndarray) -> np.ndarray:
        return dynamics.propagate(x, self.dt, self.mu, self.omega, self.integrator, self.acceleration_time_s)

    def F(self, x: np.ndarray) -> np.ndarray:
        return dynamics.transition_jacobian(x, self.dt, self.mu, self.omega, self.integrator,
                                            self.acceleration_time_s)  # fmt: skip

    def predict(self, x: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return predict(x, P, self.f, self.F(x), self.Q)

    def kalman_update(self, x, P, z, hx, H, R, adaptive: bool):
        """The Kalman arithmetic (a seam: the benchmark swaps in filterpy's here)."""
        return update(x, P, z, hx, H, R, adaptive=adaptive)

    # -- the catalog seen from a state ---------------------------------------------------------------
    def predicted_craters(self, x: np.ndarray, C: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Catalog craters in view from the state x: catalog_row, pixel x, y and apparent semi-axis a."""
        seen = self.index.seen_craters(self.camera, self.model.pose(x[3:6], C))
        keep = 2 * seen["a"] >= self.min_diameter_px
        return {k: v[keep] for k, v in seen.items()}

    # -- one frame -----------------------------------------------------------------------------------
    def update(self, x: np.ndarray, P: np.ndarray, frame: Frame, k: int) -> tuple[np.ndarray, np.ndarray, StepInfo]:
        info = StepInfo()
        det = frame.detections
        pred = self.predicted_craters(x, frame.C)
        pairs = self.matcher.match(det, pred, k)
        info.matched = len(pairs)
        if len(pairs):
            landmarks = self.index.unit[pred["catalog_row"][pairs.cat]] * self.index.radius
            z = xy(det)[pairs.det].reshape(-1)
            hx = self.model.h(x, landmarks, frame.C)
            H = self.model.H(x, landmarks, frame.C)
            # Residual gating in the image plane: each crater's 2-D residual against its own predicted spread.
            y = (z - hx).reshape(-1, 2)
            Hr = H[:, 3:6].reshape(-1, 2, 3)
            S_blocks = np.einsum("iak,kl,ibl->iab", Hr, P[3:6, 3:6], Hr)
            r2 = self.measurement_variance(landmarks, frame.C, x)
            S_blocks += r2[:, None, None] * np.eye(2)
            d2 = np.einsum("ia,iab,ib->i", y, np.linalg.inv(S_blocks), y)
            keep = d2 <= self.gate2
            if keep.sum() < 0.5 * len(keep):
                # Most pairs fail: either the pairs are wrong or P is overconfident. The matcher's pairs agree
                # with each other, so trust that: gate against their common residual instead (adaptive R
                # then absorbs the surprise) -- a filter that refuses every measurement never recovers.
                rel = y - np.median(y, axis=0)
                keep = np.einsum("ia,ia->i", rel, rel) <= self.gate2 * r2
                info.regated = True
            info.used = int(keep.sum())
            if "catalog_row" in det:
                truth = np.asarray(det["catalog_row"])[pairs.det[keep]]
                info.correct = int((truth == pred["catalog_row"][pairs.cat[keep]]).sum())
            if info.used:
                k2 = np.repeat(keep, 2)
                R = np.diag(np.repeat(r2[keep], 2))
                x_new, P_new, inn = self.kalman_update(x, P, z[k2], hx[k2], H[k2], R, self.adaptive)
                info.nis, info.r_scale = inn.nis, inn.scale
                if self.adaptive or inn.nis <= chi2.ppf(self.gate_probability, len(inn.y)):
                    x, P = x_new, P_new
                else:  # without adaptive R, an inconsistent innovation is refused rather than absorbed
                    info.rejected_update = True
        if self.alt_sigma is not None and frame.altitude_m is not None:
            z_alt, h_alt = np.array([frame.altitude_m]), altitude_h(x, self.radius)
            x, P, _ = self.kalman_update(x, P, z_alt, h_alt, altitude_H(x), np.array([[self.alt_sigma**2]]), False)
        info.healthy = bool(np.isfinite(x).all() and is_spd(P))
        return x, P, info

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
from trn.nav import gravity as sh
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
        few_fix_sigma_px: float | None = None,
        reacquire_frames: int | None = None,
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
        gravity_degree: int | None = None,
        gravity_file: str | None = None,
        acceleration_sigma: float | str | None = None,
        acceleration_time_s: float | str = 300.0,
        crater_bias_sigma_px: float | str | None = None,
        crater_drift_sigma_pxps: float | str | None = None,
        crater_white_sigma_px: float | str | None = None,
        pointing_states: bool = False,
        pointing_sigma_px: float | None = None,
        rotation_state: bool = False,
        rotation_sigma_rad: float | None = None,
        scale_state: bool = False,
        scale_sigma: float | None = None,
        common_offset_sigma_px: float | str | None = None,
        common_bias_sigma_px: float | str | None = None,
        common_bias_time_s: float | str | None = None,
        common_drift_sigma_pxps: float | str | None = None,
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
        # The filter's own gravity model: the point mass, or a spherical-harmonic field to `gravity_degree`
        # (GRGM900C from `gravity_file`), as flight filters carry; the Gauss-Markov states then estimate what
        # the truth has beyond it. F keeps the point mass's gradient (the field's terms are ~1e-3 of it).
        self.gravity_degree = int(gravity_degree or 0)
        if self.gravity_degree == 1 or self.gravity_degree < 0:
            raise ValueError(f"filter.gravity_degree={gravity_degree}: expected null or 0 (point mass), or >= 2")
        self.field = sh.truth_gravity(self.gravity_degree, gravity_file) if self.gravity_degree else None
        _refuse_auto("trn.sim.setup.acceleration_model", acceleration_sigma=acceleration_sigma,
                     acceleration_time_s=acceleration_time_s)  # fmt: skip
        # The Gauss-Markov sigma: one number, the same along every Moon-fixed axis; or three, along the local axes
        # (up, along track, cross track) of the current estimate -- what a field leaves out at orbit height is
        # mostly radial, and a radial pull the filter underrates biases its along-track velocity (with the
        # altimeter holding the radius, v^2 / r = g sets the speed: dv = r dg / 2v, experiments/mc_5km/README.md).
        self.acceleration_sigma, self.acceleration_axes = _acceleration_sigma(acceleration_sigma)
        self.acceleration_time_s = float(acceleration_time_s)
        if self.acceleration_sigma is None:
            self.Q = dynamics.process_noise(self.dt, float(sigma_acc))
        elif self.acceleration_axes == "fixed":
            self.Q = dynamics.gauss_markov_noise(self.dt, float(sigma_acc), float(self.acceleration_sigma[0]),
                                                 self.acceleration_time_s)  # fmt: skip
        else:  # Q(x) = Q_white + Q_s (x) Sigma(x): the discretisation is linear in the driving covariance
            self.Q = dynamics.gauss_markov_noise(self.dt, float(sigma_acc), 0.0, self.acceleration_time_s)
            self._Q_unit = dynamics.gauss_markov_noise(self.dt, 0.0, 1.0, self.acceleration_time_s)[::3, ::3]
        self.omega = OMEGA_MOON if frame_rotation else 0.0
        if integrator not in dynamics.INTEGRATORS:
            raise ValueError(f"filter.integrator={integrator!r}: expected one of {dynamics.INTEGRATORS}")
        self.integrator = integrator
        self.mu, self.radius = float(mu), float(radius)
        self.gate_probability, self.adaptive = float(gate_probability), bool(adaptive_r)
        self.few_fix_sigma_px = None if few_fix_sigma_px is None else float(few_fix_sigma_px)
        # After this many frames in a row with no fix used, the matcher is handed the frame count of a fresh start
        # (k = 0: its acquisition mode, e.g. the quadrant spread's pre-shift) until a fix is used again.
        if reacquire_frames is not None and int(reacquire_frames) < 1:
            raise ValueError(f"filter.reacquire_frames={reacquire_frames}: expected >= 1 or null")
        self.reacquire_frames = None if reacquire_frames is None else int(reacquire_frames)
        self._unfed = 0  # frames in a row with no fix used (reset at k = 0, a trial's first frame)
        self.gate2 = chi2.ppf(self.gate_probability, 2)  # per-crater Mahalanobis gate (2 dof)
        self.alt_sigma = None if altimeter_sigma_m in (None, 0) else float(altimeter_sigma_m)
        self.min_diameter_px = float(min_diameter_px)
        # The catalog's own position error (m, per horizontal axis), projected into R crater by crater. It is
        # the same error every frame the crater is in view: over a track of n frames it carries the
        # information of one frame, so its variance enters R times n (`landmark_track_frames`, measured by
        # the Monte Carlo set-up; the finite-track factor of decorrelation_factor at rho -> 1).
        self.landmark_sigma_m = float(landmark_sigma_m or 0.0)
        self.landmark_inflation = max(1.0, float(landmark_track_frames or 1.0))
        # Per-crater error states: a crater's error is mostly its own, the same from frame to frame (its catalog
        # position error; the detector's bias for that crater's look), drifting as it crosses the image. With
        # `crater_bias_sigma_px`, each matched crater gets states while in view: its bias b (image plane, px;
        # prior sigma that, plus its catalog error at the camera's scale) and, with `crater_drift_sigma_pxps`,
        # its drift d (px/s): b <- b + d dt. R then holds only the white rest, `crater_white_sigma_px` (default
        # sigma_px x r_scale). x = [v, r, (a_u), (c), b_1, (d_1), b_2, ...]; a crater's states are dropped when
        # it leaves the view -- exact marginalisation.
        _refuse_auto(
            "trn.sim.setup.crater_state_model",
            crater_bias_sigma_px=crater_bias_sigma_px,
            crater_drift_sigma_pxps=crater_drift_sigma_pxps,
            crater_white_sigma_px=crater_white_sigma_px,
        )
        self.crater_bias_sigma = None if crater_bias_sigma_px is None else float(crater_bias_sigma_px)
        if self.crater_bias_sigma is not None and self.error_correlation_time_s:
            raise ValueError("filter.crater_bias_sigma_px and filter.error_correlation_time_s are two models of "
                             "the same correlated error: set one, the other null")  # fmt: skip
        self.crater_drift_sigma = float(crater_drift_sigma_pxps or 0.0)
        self.crater_white_sigma = self.sigma_r if crater_white_sigma_px is None else float(crater_white_sigma_px)
        self.bias_rows = np.zeros(0, dtype=np.int64)  # catalog rows of the crater states in x, in order
        # The camera misalignment estimated rather than considered: its image-plane offset c (px, constant),
        # common to every crater of every frame, as two states after the dynamic ones (a prior sigma per axis:
        # the Monte Carlo set-up's, from its truth model). Crater fixes alone cannot tell c from the position;
        # the dynamics over an arc can, a little -- the filter's covariance says how much.
        self.pointing_states = bool(pointing_states)
        self.pointing_sigma_px = float(pointing_sigma_px or 0.0) if self.pointing_states else 0.0
        if self.pointing_sigma_px and self.consider_sigma_m:
            raise ValueError("filter: the pointing offset is either estimated (pointing_sigma_px) or considered "
                             "(consider_pointing_sigma_m), not both")  # fmt: skip
        # The camera's misalignment about its boresight turns the image: a crater at p from the image centre c
        # moves by psi (-(p_y - c_y), p_x - c_x), and as it crosses the image along track its error grows across
        # track -- every crater alike, psi v / gsd (4e-4 rad: 1.7e-3 px/s, 0.65 m/s of cross-track velocity to a
        # filter that does not know it; the consider term holds only the offset of the other two axes). With
        # `rotation_state`, psi is one constant state (prior sigma from the truth model's misalignment), after the
        # common offsets: the rotation is seen in the spread of each frame's craters, as an offset is not.
        self.rotation_sigma = float(rotation_sigma_rad or 0.0) if rotation_state else 0.0
        # The camera's scale (focal length, or an orthographic patch's pixel scale) known to a relative error s:
        # every crater sits (1 + s) times as far from the image centre as the model puts it. To the fixes that
        # is mostly altitude (s h: 10 m at 100 km for 1e-4), but it also scales the craters' flow across the
        # image -- s v of ground speed, 0.16 m/s at 1.6 km/s, every frame alike, which no crater or drift state
        # holds. With `scale_state`, s is one constant state after the turn (prior sigma: the truth model's).
        self.scale_sigma = float(scale_sigma or 0.0) if scale_state else 0.0
        # The detector's error common to every crater of a frame (the same sun, the same terrain type: shading
        # moves every centre the same way), varying slowly along the orbit: two more image-plane states g,
        # first-order Gauss-Markov of `common_bias_sigma_px` and `common_bias_time_s`. Invisible in the
        # innovations (it moves the fix, not the residuals), so it must be modelled to be stated.
        # A constant part of it (`common_offset_sigma_px`: the sun's direction, fixed) is two more, constant.
        _refuse_auto(
            "trn.sim.setup.crater_state_model",
            common_offset_sigma_px=common_offset_sigma_px,
            common_bias_sigma_px=common_bias_sigma_px,
            common_bias_time_s=common_bias_time_s,
            common_drift_sigma_pxps=common_drift_sigma_pxps,
        )
        # (sigma, phi) of each common image-plane offset in x, per image axis (u, v), in order: the pointing
        # offset, the detector's constant offset, its Gauss-Markov part g. Each sigma and time is one number or
        # one per axis: the sun's direction is fixed in the image, and the shading shift along it is larger and
        # longer-lived than across it (experiments/mc_5km/README.md).
        # An axis fitted at zero keeps a floor of COMMON_SIGMA_FLOOR_PX: a state of no variance has no Cholesky
        # factor (the health check), and 1e-3 px moves no fix.
        self.common_blocks = [(np.full(2, self.pointing_sigma_px), np.ones(2))] if self.pointing_sigma_px else []
        offset = per_axis(common_offset_sigma_px, "filter.common_offset_sigma_px")
        if offset.any():
            self.common_blocks.append((np.maximum(offset, COMMON_SIGMA_FLOOR_PX), np.ones(2)))
        bias = per_axis(common_bias_sigma_px, "filter.common_bias_sigma_px")
        if bias.any():
            tau = per_axis(common_bias_time_s, "filter.common_bias_time_s")
            phi = dynamics.markov_phi(self.dt, tau)  # an axis with no time: constant
            self.common_blocks.append((np.maximum(bias, COMMON_SIGMA_FLOOR_PX), phi))
        # A drift every crater's bias shares (px/s; the detector's error changing alike as every crater crosses
        # the image): two constant states D after the offsets, b_i <- b_i + (d_i + D) dt. Needs crater states.
        self.common_drift_sigma = float(common_drift_sigma_pxps or 0.0)
        if self.common_drift_sigma and self.crater_bias_sigma is None:
            raise ValueError("filter.common_drift_sigma_pxps drifts the crater states: it needs "
                             "filter.crater_bias_sigma_px")  # fmt: skip

    def with_view(self, index: CraterIndex, camera: Camera) -> CraterNavigator:
        """This filter with another catalog and camera model (a Monte Carlo realization's erroneous ones)."""
        out = copy.copy(self)
        out.index, out.camera = index, camera
        out.model = CraterMeasurement(camera, self.model.attitude, self.model.jacobian, self.model.step)
        return out

    @property
    def n_dynamic(self) -> int:
        """6 ([v, r]) or 9 ([v, r, a_u] with the Gauss-Markov acceleration): the states f moves."""
        return 6 if self.acceleration_sigma is None else 9

    @property
    def n_states(self) -> int:
        """The states every flight has: the dynamic ones, then the pointing offset c when estimated (the
        crater states follow while craters are in view)."""
        return self.scale_index + (1 if self.scale_sigma else 0) + (2 if self.common_drift_sigma else 0)

    @property
    def rotation_index(self) -> int:
        """Where the boresight rotation psi sits in x (when estimated): after the common offsets."""
        return self.n_dynamic + 2 * len(self.common_blocks)

    @property
    def scale_index(self) -> int:
        """Where the camera's scale error s sits in x (when estimated): after the turn."""
        return self.rotation_index + (1 if self.rotation_sigma else 0)

    @property
    def crater_biases(self) -> bool:
        return self.crater_bias_sigma is not None

    @property
    def per_crater(self) -> int:
        """States per crater in view: bias (u, v), and drift (u, v) when modelled."""
        return 4 if self.crater_drift_sigma else 2

    def initial_state(self, x: np.ndarray) -> np.ndarray:
        """The filter's state from a [v, r] estimate (a_u starts at zero, its mean). Starts a flight: no
        crater states yet (a navigator flies one trial at a time)."""
        self.bias_rows = np.zeros(0, dtype=np.int64)
        return np.concatenate([x[:6], np.zeros(self.n_states - 6)])

    def initial_covariance(self, P0: np.ndarray, x: np.ndarray | None = None) -> np.ndarray:
        """The filter's P from the [v, r] prior covariance (a_u: its steady-state covariance, at the state x
        when its sigma is per local axis)."""
        P = np.zeros((self.n_states, self.n_states))
        P[:6, :6] = P0[:6, :6]
        if self.acceleration_sigma is not None:
            P[6:9, 6:9] = self.acceleration_covariance(x)
        for i, (sigma, _phi) in enumerate(self.common_blocks):
            j = self.n_dynamic + 2 * i
            P[j : j + 2, j : j + 2] = np.diag(np.broadcast_to(sigma, 2) ** 2)
        if self.rotation_sigma:
            P[self.rotation_index, self.rotation_index] = self.rotation_sigma**2
        if self.scale_sigma:
            P[self.scale_index, self.scale_index] = self.scale_sigma**2
        if self.common_drift_sigma:
            P[self.n_states - 2 :, self.n_states - 2 :] = self.common_drift_sigma**2 * np.eye(2)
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
        """Per-crater pixel variance (m,) of R: the detector's sigma_r^2 plus the catalog position error seen at
        the camera's scale -- with crater states, only the detector's white part (the rest is in the states)."""
        if self.crater_biases:
            return np.full(len(landmarks), self.crater_white_sigma**2)
        return self.sigma_r**2 + self.landmark_inflation * self.catalog_variance_px(landmarks, C, x)

    def catalog_variance_px(self, landmarks: np.ndarray, C: np.ndarray | None, x: np.ndarray) -> np.ndarray:
        """Per-axis variance (m,) of each crater's catalog position error seen at the camera's scale (px^2)."""
        if not self.landmark_sigma_m:
            return np.zeros(len(landmarks))
        ppm = self.camera.pixels_per_metre(self.model.pose(x[3:6], C), landmarks)
        return (self.landmark_sigma_m * ppm) ** 2

    def acceleration_covariance(self, x: np.ndarray | None = None) -> np.ndarray:
        """The Gauss-Markov acceleration's steady-state covariance (3, 3), Moon-fixed axes (at the state x when
        its sigma is per local axis)."""
        if self.acceleration_axes == "fixed":
            return np.diag(self.acceleration_sigma**2)
        if x is None:
            raise ValueError("filter.acceleration_sigma per local axis: the covariance needs the state")
        return dynamics.local_acceleration_covariance(x, self.acceleration_sigma)

    def process_noise(self, x: np.ndarray) -> np.ndarray:
        """Q of the dynamic states over one step from x."""
        if self.acceleration_sigma is None or self.acceleration_axes == "fixed":
            return self.Q
        return self.Q + np.kron(self._Q_unit, self.acceleration_covariance(x))

    # -- models as callables -------------------------------------------------------------------------
    def f(self, x: np.ndarray) -> np.ndarray:
        return dynamics.propagate(x, self.dt, self.mu, self.omega, self.integrator, self.acceleration_time_s,
                                  self.field)  # fmt: skip

    def F(self, x: np.ndarray) -> np.ndarray:
        return dynamics.transition_jacobian(x, self.dt, self.mu, self.omega, self.integrator,
                                            self.acceleration_time_s)  # fmt: skip

    def predict(self, x: np.ndarray, P: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        nd, n = self.n_dynamic, self.n_states
        if len(x) == nd:
            return predict(x, P, self.f, self.F(x), self.process_noise(x))
        # The pointing offset stays; each crater's bias moves by its drift.
        F = np.eye(len(x))
        F[:nd, :nd] = self.F(x[:nd])
        b = np.arange(n, len(x), self.per_crater)  # each crater's bias (u)
        if self.crater_drift_sigma:
            F[b, b + 2] = F[b + 1, b + 3] = self.dt
        if self.common_drift_sigma:
            F[b, n - 2] = F[b + 1, n - 1] = self.dt
        Q = np.zeros((len(x), len(x)))
        Q[:nd, :nd] = self.process_noise(x[:nd])
        for i, (sigma, phi) in enumerate(self.common_blocks):  # the common offsets: Gauss-Markov (phi 1: constant)
            j = nd + 2 * i
            sigma, phi = np.broadcast_to(sigma, 2), np.broadcast_to(phi, 2)
            F[j : j + 2, j : j + 2] = np.diag(phi)
            Q[j : j + 2, j : j + 2] = np.diag(sigma**2 * (1.0 - phi**2))
        return predict(x, P, lambda s: np.concatenate([self.f(s[:nd]), F[nd:, nd:] @ s[nd:]]), F, Q)

    # -- crater states ---------------------------------------------------------------------------------
    def crater_bias_variance(self, landmarks: np.ndarray, C: np.ndarray | None, x: np.ndarray) -> np.ndarray:
        """Prior per-axis variance (m,) of a crater's bias when it is first matched: the detector's bias at a
        track's first frame plus the crater's catalog position error at the camera's scale."""
        return self.crater_bias_sigma**2 + self.catalog_variance_px(landmarks, C, x)

    def with_crater_states(self, x: np.ndarray, P: np.ndarray, rows: np.ndarray, b2: np.ndarray):
        """x, P with states (zero mean; bias variance b2 per axis, drift the configured one) for each catalog row
        not yet among them."""
        new = ~np.isin(rows, self.bias_rows)
        if not new.any():
            return x, P
        rows, b2 = rows[new], b2[new]
        k = self.per_crater * len(rows)
        P_new = np.zeros((len(x) + k, len(x) + k))
        P_new[: len(x), : len(x)] = P
        prior = np.stack([b2, b2, *([np.full(len(b2), self.crater_drift_sigma**2)] * (self.per_crater - 2))], axis=1)
        P_new[len(x) :, len(x) :] = np.diag(prior.reshape(-1))
        self.bias_rows = np.concatenate([self.bias_rows, rows.astype(np.int64)])
        return np.concatenate([x, np.zeros(k)]), P_new

    def without_crater_states(self, x: np.ndarray, P: np.ndarray, in_view: np.ndarray):
        """x, P marginalised over the states of craters no longer in view (their rows and columns dropped)."""
        gone = ~np.isin(self.bias_rows, in_view)
        if not gone.any():
            return x, P
        n = self.n_states
        keep = np.concatenate([np.ones(n, bool), np.repeat(~gone, self.per_crater)])
        self.bias_rows = self.bias_rows[~gone]
        return x[keep], P[np.ix_(keep, keep)]

    def crater_state_columns(self, rows: np.ndarray) -> np.ndarray:
        """Index in x of the first (u) state of each catalog row's crater states."""
        where = {int(r): i for i, r in enumerate(self.bias_rows)}
        return self.n_states + self.per_crater * np.array([where[int(r)] for r in rows], dtype=np.int64)

    def kalman_update(self, x, P, z, hx, H, R, adaptive: bool):
        """The Kalman arithmetic (a seam: the benchmark swaps in filterpy's here)."""
        return update(x, P, z, hx, H, R, adaptive=adaptive)

    # -- the catalog seen from a state ---------------------------------------------------------------
    def predicted_craters(self, x: np.ndarray, C: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Catalog craters in view from the state x: catalog_row, pixel x, y and apparent semi-axis a."""
        seen = self.index.seen_craters(self.camera, self.model.pose(x[3:6], C))
        keep = 2 * seen["a"] >= self.min_diameter_px
        return {k: v[keep] for k, v in seen.items()}

    def landmark_points(self, x: np.ndarray, C: np.ndarray | None, rows: np.ndarray) -> np.ndarray:
        """The points h(x) projects for catalog rows: each crater's centre or, under perspective, the point
        whose projection is its rim's image centre seen from x (`Camera.rim_centre_points`; a shift of
        hundredths of a pixel, held fixed in the Jacobian, that moves every crater the same way)."""
        centres = self.index.unit[rows] * self.index.radius
        if not self.camera.perspective:
            return centres
        return self.camera.rim_centre_points(self.model.pose(x[3:6], C), centres, self.index.diameter_m[rows] / 2)

    # -- one frame -----------------------------------------------------------------------------------
    def matcher_frame(self, k: int) -> int:
        """The frame number the matcher sees: k, or 0 (a fresh start: its acquisition mode) once
        `reacquire_frames` frames in a row used no fix -- a trial that starts too far off to lock in the
        matcher's first frames, or that lost its fixes, tries again rather than coasting for good."""
        if self.reacquire_frames is not None and self._unfed >= self.reacquire_frames:
            return 0
        return k

    def update(self, x: np.ndarray, P: np.ndarray, frame: Frame, k: int) -> tuple[np.ndarray, np.ndarray, StepInfo]:
        info = StepInfo()
        if k == 0:  # a trial's first frame: no run of unfed frames carried over from the last trial
            self._unfed = 0
        det = frame.detections
        pred = self.predicted_craters(x, frame.C)
        pairs = self.matcher.match(det, pred, self.matcher_frame(k))
        info.matched = len(pairs)
        if len(pairs):
            landmarks = self.landmark_points(x, frame.C, pred["catalog_row"][pairs.cat])
            z = xy(det)[pairs.det].reshape(-1)
            if self.crater_biases:
                rows = pred["catalog_row"][pairs.cat]
                x, P = self.with_crater_states(x, P, rows, self.crater_bias_variance(landmarks, frame.C, x))
            hx = self.model.h(x, landmarks, frame.C)
            H = self.model.H(x, landmarks, frame.C)
            rel = hx.reshape(-1, 2) - np.asarray(self.camera.center, dtype=float)  # before any offset moves it
            if self.rotation_sigma:  # the image turned by psi about its centre
                turn = np.stack([-rel[:, 1], rel[:, 0]], axis=1).reshape(-1)
                H[:, self.rotation_index] = turn
                hx = hx + x[self.rotation_index] * turn
            if self.scale_sigma:  # ... and scaled by 1 + s about it
                H[:, self.scale_index] = rel.reshape(-1)
                hx = hx + x[self.scale_index] * rel.reshape(-1)
            if self.crater_biases:  # each measurement is its crater's projection plus its crater states
                cols = self.crater_state_columns(rows)
                idx = np.arange(len(rows))
                H[2 * idx, cols], H[2 * idx + 1, cols + 1] = 1.0, 1.0
                hx = hx + x[np.stack([cols, cols + 1], axis=1).reshape(-1)]
            for i in range(len(self.common_blocks)):  # ... and the offsets common to every crater
                j = self.n_dynamic + 2 * i
                H[:, j : j + 2] = np.tile(np.eye(2), (len(landmarks), 1))
                hx = hx + np.tile(x[j : j + 2], len(landmarks))
            # Residual gating in the image plane: each crater's 2-D residual against its own predicted spread.
            y = (z - hx).reshape(-1, 2)
            Hr = H.reshape(-1, 2, len(x))
            # H P first, as one matrix product: a three-operand einsum loops over every index at once
            S_blocks = np.einsum("iak,ibk->iab", (H @ P).reshape(Hr.shape), Hr)
            predicted_var = np.einsum("iaa->i", S_blocks) / 2  # per axis, the prediction's own (no R)
            r2 = self.measurement_variance(landmarks, frame.C, x)
            S_blocks += r2[:, None, None] * np.eye(2)
            d2 = np.einsum("ia,iab,ib->i", y, np.linalg.inv(S_blocks), y)
            keep = d2 <= self.gate2
            if keep.sum() < 0.5 * len(keep) and len(keep) >= REGATE_MIN_PAIRS:
                # Most pairs fail: either the pairs are wrong or P is overconfident. The matcher's pairs agree
                # with each other, so trust that: gate against their common residual instead (adaptive R
                # then absorbs the surprise) -- a filter that refuses every measurement never recovers.
                # One or two pairs carry no such agreement (a lone pair is its own median): refused.
                rel = y - np.median(y, axis=0)
                keep = np.einsum("ia,ia->i", rel, rel) <= self.gate2 * r2
                info.regated = True
            # One or two fixes while the prediction's own spread in the image (H P H', no R) is wider than
            # few_fix_sigma_px: a wrong crater within the matcher's reach is then about as likely as the right one,
            # and nothing cross-checks them -- refused (mc_1km_500_guarded's lost trial: one or two wrong fixes a
            # frame, 3 sigma 7 km, collapsed P to 0.65 km 7 km from the truth).
            few = self.few_fix_sigma_px is not None and len(keep) < REGATE_MIN_PAIRS
            if few and np.sqrt(np.median(predicted_var)) > self.few_fix_sigma_px:
                keep[:] = False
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
        self._unfed = 0 if info.used else self._unfed + 1
        if self.crater_biases:
            x, P = self.without_crater_states(x, P, pred["catalog_row"])
        if self.alt_sigma is not None and frame.altitude_m is not None:
            z_alt, h_alt = np.array([frame.altitude_m]), altitude_h(x, self.radius)
            x, P, _ = self.kalman_update(x, P, z_alt, h_alt, altitude_H(x), np.array([[self.alt_sigma**2]]), False)
        info.healthy = bool(np.isfinite(x).all() and is_spd(P))
        return x, P, info


#: Pairs a frame needs before the gate may be bypassed for their common residual: the matcher's consensus check
#: (trn.match.base.consensus) runs from three; with one or two, nothing says the pairs are right and P wrong.
REGATE_MIN_PAIRS = 3


def _acceleration_sigma(value) -> tuple[np.ndarray | None, str]:
    """filter.acceleration_sigma as (per-axis sigmas (3,) or None, 'fixed' | 'local'): null / 0 -> no states; a
    number -> that sigma along every Moon-fixed axis; three numbers -> up, along track, cross track."""
    sigma = np.array([float(v) for v in value] if hasattr(value, "__len__") else [float(value or 0.0)])
    if sigma.size == 1 and not sigma[0]:
        return None, "fixed"
    if sigma.size == 1:
        return np.repeat(sigma, 3), "fixed"
    if sigma.size != 3 or not np.all(np.isfinite(sigma)) or np.any(sigma < 0):
        raise ValueError(f"filter.acceleration_sigma={value!r}: expected null, a number, or three non-negative "
                         "numbers [up, along track, cross track] (m/s^2)")  # fmt: skip
    return sigma, "local"


def _refuse_auto(measured_by: str, **settings) -> None:
    """'auto' settings are measured by the Monte Carlo set-up (`measured_by`) before the filter is built: one
    reaching the filter itself is named."""
    for key, value in settings.items():
        if isinstance(value, str):
            raise ValueError(f"filter.{key}={value!r}: 'auto' is measured by the Monte Carlo set-up "
                             f"({measured_by}); give a number here")  # fmt: skip


COMMON_SIGMA_FLOOR_PX = 1e-3


def per_axis(value, key: str) -> np.ndarray:
    """A setting given as one number (both image axes) or two ([u, v]) as two non-negative floats; null -> 0."""
    v = np.array([float(x) for x in value] if hasattr(value, "__len__") else [float(value or 0.0)] * 2)
    if v.size != 2 or not np.all(np.isfinite(v)) or np.any(v < 0):
        raise ValueError(f"{key}={value!r}: expected null, a number or two non-negative numbers [u, v]")
    return v

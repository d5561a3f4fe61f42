"""Motion models in the Moon-fixed (LCLF) frame, state x = [v, r] (m/s, m) as in the paper.

- `propagate` / `transition_jacobian`: the filter's model -- point-mass gravity (plus, by default, the
  rotating frame's Coriolis and centrifugal terms, which a Moon-fixed filter otherwise has to absorb as
  process noise), stepped by RK4 (default) or by the paper's discrete kinematic step (a evaluated at the
  current estimate), whose along-track velocity error is systematic and no white Q describes it;
- `process_noise`: Q of white acceleration noise; `gauss_markov_noise`: Q of the same plus a first-order
  Gauss-Markov acceleration carried as three more states, x = [v, r, a_u] (dynamic model compensation:
  Tapley, Schutz & Born 2004, Statistical Orbit Determination, Sec. 4.9): the unmodelled part of the
  truth's gravity varies slowly along the orbit, which a white Q cannot describe; its sigma isotropic or
  per local axis (`local_acceleration_covariance`). `propagate` and
  `transition_jacobian` take either state;
- `truth_orbit`: the truth, integrated accurately (`solve_ivp`, DOP853, tight tolerances): a circular
  orbit, or a descent coast from apolune toward a lower perilune; `truth_transition`: its state-transition
  matrices along the trajectory (for the Cramer-Rao bound). With `gravity_degree` >= 2 the truth's gravity
  is a lunar spherical-harmonic field (`trn.nav.gravity`: GRGM900C to that degree and order), which the
  filter's point mass does not model; 0 or null keeps the point mass `mu`.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy.integrate import solve_ivp

from trn.geo.constants import GM_MOON, OMEGA_MOON, R_MOON
from trn.geo.frames import local_axes, orbit_plane, xyz_to_latlonalt
from trn.nav import gravity as sh

OMEGA = np.array([0.0, 0.0, OMEGA_MOON])


def acceleration(r: np.ndarray, v: np.ndarray, mu: float = GM_MOON, omega: float = OMEGA_MOON) -> np.ndarray:
    """Point-mass gravity plus the apparent forces of a frame turning at `omega` rad/s about +z."""
    n = math.sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2])
    a = -mu / (n * n * n) * r
    if omega:  # -2 w x v - w x (w x r) for w = omega z, written out (this runs every step of every trial)
        w2 = omega * omega
        a = a + np.array([2.0 * omega * v[1] + w2 * r[0], -2.0 * omega * v[0] + w2 * r[1], 0.0])
    return a


INTEGRATORS = ("rk4", "kinematic")


def propagate(x: np.ndarray, dt: float, mu: float = GM_MOON, omega: float = OMEGA_MOON,
              integrator: str = "rk4", acceleration_time_s: float | None = None,
              field: sh.GravityField | None = None) -> np.ndarray:  # fmt: skip
    """f(x) over one step dt.

    - `kinematic` (the paper's): v_k = v + a dt, r_k = r + v dt + a dt^2 / 2 with a at the previous state.
      Its velocity error is systematic, about |da/dt| dt^2 / 2 per step along track (6.5e-4 m/s at 100 km
      with dt = 1 s): an unmodelled drag that white process noise does not describe;
    - `rk4`: one classical Runge-Kutta step, local error ~ (omega_orbit dt)^5: the truth's dynamics to
      round-off at these step sizes.

    A 9-state x = [v, r, a_u] adds a_u to the acceleration over the step (held constant: |a_u| dt / tau
    is small) and decays it by exp(-dt / tau), tau = `acceleration_time_s`. With a `field` (the filter's own
    spherical-harmonic model), its non-central terms are added to the point mass.
    """
    if len(x) == 9:
        a_u = x[6:]
        phi = float(np.exp(-dt / float(acceleration_time_s)))
        return np.concatenate([_propagate(x[:6], dt, mu, omega, integrator, a_u, field), phi * a_u])
    return _propagate(x, dt, mu, omega, integrator, None, field)


def _propagate(x, dt, mu, omega, integrator, a_u, field=None):
    def total(r, v):
        a = acceleration(r, v, mu, omega)
        if field is not None:
            a = a + sh.non_central(r, field)
        return a if a_u is None else a + a_u

    if integrator == "kinematic":
        v, r = x[:3], x[3:]
        a = total(r, v)
        return np.concatenate([v + a * dt, r + v * dt + 0.5 * a * dt * dt])
    if integrator != "rk4":
        raise ValueError(f"filter.integrator={integrator!r}: expected one of {INTEGRATORS}")

    def rate(s):  # d[v, r]/dt
        return np.concatenate([total(s[3:], s[:3]), s[:3]])

    k1 = rate(x)
    k2 = rate(x + 0.5 * dt * k1)
    k3 = rate(x + 0.5 * dt * k2)
    k4 = rate(x + dt * k3)
    return x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _cross_matrix(w: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])


def rate_jacobian(x: np.ndarray, mu: float = GM_MOON, omega: float = OMEGA_MOON) -> np.ndarray:
    """A = d(dx/dt)/dx of the continuous motion [v, r]' = [a(r, v), v] at x, in the [v, r] ordering."""
    r = x[3:]
    n = np.linalg.norm(r)
    A = np.zeros((6, 6))
    A[:3, 3:] = -mu * (np.eye(3) / n**3 - 3.0 * np.outer(r, r) / n**5)  # d(gravity)/dr
    if omega:
        W = _cross_matrix(np.array([0.0, 0.0, omega]))
        A[:3, :3] = -2.0 * W
        A[:3, 3:] -= W @ W
    A[3:, :3] = np.eye(3)
    return A


def transition_jacobian(x: np.ndarray, dt: float, mu: float = GM_MOON, omega: float = OMEGA_MOON,
                        integrator: str = "rk4", acceleration_time_s: float | None = None) -> np.ndarray:  # fmt: skip
    """F = df/dx at x in the [v, r] ordering: exact for the kinematic step; for rk4, the step applied to
    the linearised motion (A frozen over the step: differs from the exact derivative by O(dA/dt dt^2)).
    A 9-state x = [v, r, a_u]: the same with a_u's columns (held over the step) and its decay."""
    A = rate_jacobian(x[:6], mu, omega)
    if len(x) == 9:
        phi = float(np.exp(-dt / float(acceleration_time_s)))
        if integrator == "rk4":
            A9 = np.zeros((9, 9))
            A9[:6, :6], A9[:3, 6:] = A, np.eye(3)  # a_u held over the step, as `propagate` does
            F = _taylor4(A9 * dt)
        else:
            F = np.zeros((9, 9))
            F[:6, :6] = _kinematic_jacobian(A, dt)
            F[:3, 6:], F[3:6, 6:] = dt * np.eye(3), 0.5 * dt * dt * np.eye(3)
        F[6:, 6:] = phi * np.eye(3)
        return F
    if integrator == "rk4":
        return _taylor4(A * dt)
    return _kinematic_jacobian(A, dt)


def _taylor4(Adt: np.ndarray) -> np.ndarray:
    """What one RK4 step does to a linear system: the 4th-order Taylor series of exp(A dt)."""
    F = np.eye(len(Adt))
    term = np.eye(len(Adt))
    for i in range(1, 5):
        term = term @ Adt / i
        F = F + term
    return F


def _kinematic_jacobian(A: np.ndarray, dt: float) -> np.ndarray:
    A_v, G = A[:3, :3], A[:3, 3:]
    eye = np.eye(3)
    F = np.empty((6, 6))
    F[:3, :3] = eye + A_v * dt
    F[:3, 3:] = G * dt
    F[3:, :3] = eye * dt + 0.5 * A_v * dt * dt
    F[3:, 3:] = eye + 0.5 * G * dt * dt
    return F


def _apparent(r: np.ndarray, v: np.ndarray, omega: float) -> np.ndarray:
    """-2 w x v - w x (w x r) for w = omega z, rows of r, v (..., 3)."""
    w2 = omega * omega
    return np.stack([2.0 * omega * v[..., 1] + w2 * r[..., 0], -2.0 * omega * v[..., 0] + w2 * r[..., 1],
                     np.zeros_like(r[..., 2])], axis=-1)  # fmt: skip


def truth_acceleration(r: np.ndarray, v: np.ndarray, mu: float = GM_MOON, omega: float = OMEGA_MOON,
                       field: sh.GravityField | None = None) -> np.ndarray:  # fmt: skip
    """The truth's acceleration at rows of r, v (..., 3): the field's gravity (None: point mass `mu`) plus
    the apparent forces of the frame turning at `omega` (the field is body-fixed: it turns with the frame)."""
    r, v = np.asarray(r, dtype=float), np.asarray(v, dtype=float)
    g = -mu * r / np.linalg.norm(r, axis=-1, keepdims=True) ** 3 if field is None else field.acceleration(r)
    return g + _apparent(r, v, omega) if omega else g


#: Step of the central differences of a field's acceleration (its gravity gradient), m: truncation ~ (h/r)^2,
#: round-off ~ 1e-16 |a| / h, both < 1e-9 of GM/r^3 at lunar orbit radii.
GRADIENT_STEP_M = 1.0


def gravity_gradient(r: np.ndarray, mu: float = GM_MOON, field: sh.GravityField | None = None) -> np.ndarray:
    """d(gravity)/dr (N, 3, 3) at rows of r (N, 3): analytic for the point mass, central differences of the
    field (one batched call of its acceleration at the 6 N displaced positions)."""
    r = np.asarray(r, dtype=float).reshape(-1, 3)
    if field is None:
        n = np.linalg.norm(r, axis=1)[:, None, None]
        return -mu * (np.eye(3)[None] / n**3 - 3.0 * r[:, :, None] * r[:, None, :] / n**5)
    h = GRADIENT_STEP_M
    steps = np.concatenate([np.eye(3), -np.eye(3)]) * h  # (6, 3)
    a = field.acceleration(r[:, None, :] + steps[None]).reshape(len(r), 2, 3, 3)  # (N, +/-, axis j, a_i)
    return np.swapaxes((a[:, 0] - a[:, 1]) / (2.0 * h), 1, 2)  # [i, j] = d a_i / d r_j


def truth_transition(x_true: np.ndarray, dt: float, mu: float = GM_MOON, omega: float = OMEGA_MOON,
                     rtol: float = 1e-10, atol: float = 1e-12, gravity_degree: int | None = None,
                     gravity_file: str | None = None) -> np.ndarray:  # fmt: skip
    """The truth's state-transition matrices (N-1, 6, 6) between consecutive frames of x_true ([v, r]):
    the variational equation dPhi/dt = A(x(t)) Phi integrated with the motion from each frame over dt
    (DOP853), with the truth's dynamics of `truth_orbit` (pass it the same `gravity_degree`, `gravity_file`).
    All frames' intervals are one batched integration (they share dt), so the field is evaluated for every
    frame at once."""
    x_true = np.asarray(x_true, dtype=float)
    N = max(len(x_true) - 1, 0)
    if N == 0:
        return np.empty((0, 6, 6))
    field = sh.truth_gravity(gravity_degree, gravity_file)
    W = _cross_matrix(np.array([0.0, 0.0, omega]))
    A_v, A_frame = -2.0 * W, -(W @ W)  # d(apparent)/dv, d(apparent)/dr

    def rhs(_t, s):
        s = s.reshape(N, 42)
        v, r, Phi = s[:, :3], s[:, 3:6], s[:, 6:].reshape(N, 6, 6)
        A = np.zeros((N, 6, 6))
        A[:, :3, :3] = A_v
        A[:, :3, 3:] = gravity_gradient(r, mu, field) + A_frame
        A[:, 3:, :3] = np.eye(3)
        return np.concatenate([truth_acceleration(r, v, mu, omega, field), v, (A @ Phi).reshape(N, 36)], axis=1).ravel()

    s0 = np.concatenate([x_true[:-1], np.tile(np.eye(6).ravel(), (N, 1))], axis=1).ravel()
    # One frame interval is a small arc (omega_orbit dt ~ 1e-3 rad at dt = 1 s): try it in one step (the
    # error control still subdivides it if the tolerances ask), not the starting heuristic's 5 or 6.
    sol = solve_ivp(rhs, (0.0, float(dt)), s0, method="DOP853", rtol=rtol, atol=atol, first_step=float(dt))
    if not sol.success:
        raise RuntimeError(f"truth_transition: integration failed: {sol.message}")
    return sol.y[:, -1].reshape(N, 42)[:, 6:].reshape(N, 6, 6)


def markov_phi(dt: float, tau_s) -> np.ndarray | float:
    """exp(-dt / tau) of a first-order Gauss-Markov state over one step, per element of `tau_s`; 1 where the time
    is None, zero or negative (no correlation time: a constant state)."""
    if tau_s is None:
        return 1.0
    tau = np.asarray(tau_s, dtype=float)
    phi = np.where(tau > 0, np.exp(-float(dt) / np.where(tau > 0, tau, 1.0)), 1.0)
    return float(phi) if phi.ndim == 0 else phi


def process_noise(dt: float, sigma_acc: float) -> np.ndarray:
    """Q of a white acceleration of spectral density sigma_acc^2 ((m/s^2)^2 / Hz), [v, r] ordering."""
    q = sigma_acc**2
    eye = np.eye(3)
    return np.block([[q * dt * eye, q * dt**2 / 2 * eye], [q * dt**2 / 2 * eye, q * dt**3 / 3 * eye]])


def gauss_markov_noise(dt: float, sigma_acc: float, sigma_u: float | np.ndarray, tau_s: float) -> np.ndarray:
    """Q (9, 9) of x = [v, r, a_u] over dt: white acceleration noise of density sigma_acc^2 on v, and a_u a
    first-order Gauss-Markov process of steady-state sigma `sigma_u` (m/s^2; or its steady-state covariance,
    a (3, 3) matrix: `local_acceleration_covariance`) and correlation time `tau_s` (driving density
    2 sigma_u^2 / tau), feeding v. Van Loan's exact discretisation of that linear model (the gravity gradient
    left out of Q, as in `process_noise`)."""
    from scipy.linalg import expm

    Sigma = np.asarray(sigma_u, dtype=float)
    Sigma = Sigma**2 * np.eye(3) if Sigma.ndim == 0 else Sigma
    eye, A = np.eye(3), np.zeros((9, 9))
    A[:3, 6:], A[3:6, :3], A[6:, 6:] = eye, eye, -eye / float(tau_s)
    Qc = np.zeros((9, 9))
    Qc[:3, :3], Qc[6:, 6:] = sigma_acc**2 * eye, 2.0 / float(tau_s) * Sigma
    M = expm(np.block([[-A, Qc], [np.zeros((9, 9)), A.T]]) * float(dt))
    Phi_T = M[9:, 9:]
    Q = Phi_T.T @ M[:9, 9:]
    return 0.5 * (Q + Q.T)


def local_acceleration_covariance(x: np.ndarray, sigma_local: np.ndarray) -> np.ndarray:
    """The Moon-fixed covariance (3, 3) of an acceleration whose sigmas along the local axes of the state x
    (`trn.geo.frames.local_axes`: up, along track, cross track) are `sigma_local` (3,), m/s^2: T' diag T.
    What a field leaves out of another is not isotropic -- at orbit height mostly radial -- and the local
    axes turn with the orbit, so its covariance in the Moon-fixed frame follows the state."""
    T = local_axes(x[:3], x[3:6])
    A = T.T @ np.diag(np.asarray(sigma_local, dtype=float) ** 2) @ T
    # symmetric to the last bit: the product's round-off is not, and the filter's health check (a Cholesky
    # factor of a symmetric P) refused a trial whose first frame had no match to symmetrise P (8 of
    # mc_1km_500_guarded's 500 trials stopped at frame 0 so, until 2026-12-18)
    return 0.5 * (A + A.T)


def _initial_state(altitude_km, inclination_deg, raan_deg, arg_lat0_deg, perilune_altitude_km, mu):
    """Inertial r, v at the start: on a circle, or at the apolune of the descent ellipse."""
    r_a = R_MOON + altitude_km * 1e3
    r_p = r_a if perilune_altitude_km is None else R_MOON + perilune_altitude_km * 1e3
    if r_p > r_a:
        raise ValueError(f"perilune_altitude_km={perilune_altitude_km} is above altitude_km={altitude_km}")
    a = (r_a + r_p) / 2
    speed = np.sqrt(mu * (2 / r_a - 1 / a))  # vis-viva, at apolune (or anywhere on the circle)
    node, in_plane = orbit_plane(inclination_deg, raan_deg)
    u = np.radians(arg_lat0_deg)
    r = r_a * (np.cos(u) * node + np.sin(u) * in_plane)
    v = speed * (-np.sin(u) * node + np.cos(u) * in_plane)
    return r, v


def truth_orbit(
    n: int,
    dt_s: float = 1.0,
    altitude_km: float = 100.0,
    inclination_deg: float = 90.0,
    raan_deg: float = 0.0,
    arg_lat0_deg: float = 0.0,
    perilune_altitude_km: float | None = None,
    moon_rotation: bool = True,
    mu: float = GM_MOON,
    delta_v_mps: list | None = None,
    rtol: float = 1e-12,
    atol: float = 1e-6,
    gravity_degree: int | None = None,
    gravity_file: str | None = None,
) -> pd.DataFrame:
    """Truth trajectory sampled every dt_s, in the Moon-fixed frame: one row per frame (frame, t, lat,
    lon, alt_km, x, y, z, vx, vy, vz), the format of `trn.data.samplers`.

    Starts at argument of latitude `arg_lat0_deg` on a circular orbit at `altitude_km`, or -- with
    `perilune_altitude_km` -- at the apolune of a coasting descent ellipse down to that perilune.
    `delta_v_mps`: a velocity error (3,) added to that start (a Monte Carlo realization's dispersion).
    `gravity_degree` (>= 1) moves it in the spherical-harmonic field of `gravity_file` (None: the shipped
    GRGM900C) to that degree and order; 0 or None: the point mass `mu`. The initial state is set with `mu`
    either way (the field's GM differs from it by 2e-8).
    """
    r0_i, v0_i = _initial_state(altitude_km, inclination_deg, raan_deg, arg_lat0_deg, perilune_altitude_km, mu)
    omega = OMEGA_MOON if moon_rotation else 0.0
    # At t = 0 the two frames coincide; the rotating-frame velocity lacks the frame's own motion.
    v0 = v0_i - np.cross([0.0, 0.0, omega], r0_i)
    if delta_v_mps is not None:
        v0 = v0 + np.asarray(delta_v_mps, dtype=float)
    t = np.arange(n) * float(dt_s)

    field = sh.truth_gravity(gravity_degree, gravity_file)

    def rhs(_t, s):
        if field is None:  # the point mass as the filter has it, to the bit
            return np.concatenate([s[3:], acceleration(s[:3], s[3:], mu, omega)])
        return np.concatenate([s[3:], truth_acceleration(s[:3], s[3:], mu, omega, field)])

    if n > 1:
        sol = solve_ivp(rhs, (0.0, float(t[-1])), np.concatenate([r0_i, v0]), method="DOP853", t_eval=t, rtol=rtol,
                        atol=atol)  # fmt: skip
        if not sol.success:
            raise RuntimeError(f"truth_orbit integration failed: {sol.message}")
        r, v = sol.y[:3].T, sol.y[3:].T
    else:
        r, v = r0_i[None], v0[None]
    lat, lon, alt = xyz_to_latlonalt(r)
    if (alt < 0).any():
        raise ValueError(f"truth_orbit reaches the surface at t = {t[np.argmax(alt < 0)]:.0f} s")
    return pd.DataFrame(
        {
            "frame": np.arange(n), "t": t, "lat": np.degrees(lat), "lon": np.degrees(lon), "alt_km": alt / 1e3,
            "x": r[:, 0], "y": r[:, 1], "z": r[:, 2], "vx": v[:, 0], "vy": v[:, 1], "vz": v[:, 2],
        }
    )  # fmt: skip

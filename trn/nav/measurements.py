"""Measurement models h(x) and their Jacobians H for the state x = [v, r].

Crater centers: the camera model's projection of matched catalog craters (the renderer's own camera, so
measurements and images agree by construction). The attitude comes from one of two places:

- `attitude="nadir"`: the patch is nadir-pointing and north-up at the *estimated* position -- the paper's
  orthographic patch, whose pixel positions then depend only on the direction of r (altitude unobservable);
- `attitude="known"`: the true attitude, given per frame (a star tracker); the pinhole camera then also
  measures range through apparent scale.

Altitude (the paper's aiding measurement): |r| - R_moon.
"""

from __future__ import annotations

import numpy as np

from trn.geo.cameras import Camera, OrthoCamera, PinholeCamera, Pose, nadir_pose
from trn.geo.constants import R_MOON

ATTITUDES = ("nadir", "known")


class CraterMeasurement:
    """h(x) = pixel centers (2m,) of m landmarks (m, 3); H by central differences (the paper's) or
    analytically."""

    def __init__(self, camera: Camera, attitude: str = "nadir", jacobian: str = "numerical", step_m: float = 1.0):
        if attitude not in ATTITUDES:
            raise ValueError(f"measurement.attitude={attitude!r}: expected one of {ATTITUDES}")
        if jacobian not in ("numerical", "analytic"):
            raise ValueError(f"measurement.jacobian={jacobian!r}: expected 'numerical' or 'analytic'")
        if isinstance(camera, OrthoCamera) and attitude == "known":
            raise ValueError(
                "measurement.attitude='known' with the orthographic camera: its pixels would not depend on the "
                "position at all; the orthographic patch is defined by the nadir point (attitude='nadir')"
            )
        self.camera, self.attitude, self.jacobian, self.step = camera, attitude, jacobian, float(step_m)

    def pose(self, r: np.ndarray, C: np.ndarray | None = None) -> Pose:
        if self.attitude == "nadir":
            return nadir_pose(r)
        if C is None:
            raise ValueError("measurement.attitude='known' needs the frame's attitude C")
        return Pose(r=np.asarray(r, dtype=float), C=C)

    def h(self, x: np.ndarray, landmarks: np.ndarray, C: np.ndarray | None = None) -> np.ndarray:
        uv, _ = self.camera.project(self.pose(x[3:6], C), landmarks)
        return uv.reshape(-1)

    def H(self, x: np.ndarray, landmarks: np.ndarray, C: np.ndarray | None = None) -> np.ndarray:
        if self.jacobian == "analytic":
            return self.H_analytic(x, landmarks, C)
        return self.H_numerical(x, landmarks, C)

    def H_numerical(self, x: np.ndarray, landmarks: np.ndarray, C: np.ndarray | None = None) -> np.ndarray:
        """Central differences on the position (pixels do not depend on velocity)."""
        m = len(landmarks)
        H = np.zeros((2 * m, len(x)))
        for j in range(3):
            d = np.zeros(len(x))
            d[3 + j] = self.step
            H[:, 3 + j] = (self.h(x + d, landmarks, C) - self.h(x - d, landmarks, C)) / (2 * self.step)
        return H

    def H_analytic(self, x: np.ndarray, landmarks: np.ndarray, C: np.ndarray | None = None) -> np.ndarray:
        r = x[3:6]
        p = np.asarray(landmarks, dtype=float)
        m = len(p)
        H = np.zeros((2 * m, len(x)))
        cam = self.camera
        if isinstance(cam, OrthoCamera):  # u = cx + p.e / gsd, v = cy - p.n / gsd; e, n at the nadir of r
            J = _ortho_jacobian(r, p) / cam.gsd
        elif isinstance(cam, PinholeCamera):
            J = _pinhole_jacobian(self.pose(r, C), p, cam.f, moving_attitude=self.attitude == "nadir")
        else:
            raise NotImplementedError(f"no analytic Jacobian for {type(cam).__name__}; use jacobian=numerical")
        H[:, 3:6] = J.reshape(2 * m, 3)
        return H


def _latlon_gradients(r: np.ndarray):
    x, y, z = r
    rho2 = x * x + y * y
    rho, n2 = np.sqrt(rho2), rho2 + z * z
    dlon = np.array([-y, x, 0.0]) / rho2
    dlat = np.array([-x * z, -y * z, rho2]) / (n2 * rho)
    lat, lon = np.arctan2(z, rho), np.arctan2(y, x)
    return lat, lon, dlat, dlon


def _ortho_jacobian(r: np.ndarray, p: np.ndarray) -> np.ndarray:
    """d(p.e, -p.n)/dr for east e and north n at the direction of r: (m, 2, 3), in metres per metre."""
    lat, lon, dlat, dlon = _latlon_gradients(r)
    sl, cl, so, co = np.sin(lat), np.cos(lat), np.sin(lon), np.cos(lon)
    de_dlon = np.array([-co, -so, 0.0])
    dn_dlat = np.array([-cl * co, -cl * so, -sl])
    dn_dlon = np.array([sl * so, -sl * co, 0.0])
    du = (p @ de_dlon)[:, None] * dlon[None, :]
    dv = -((p @ dn_dlat)[:, None] * dlat[None, :] + (p @ dn_dlon)[:, None] * dlon[None, :])
    return np.stack([du, dv], axis=1)


def _pinhole_jacobian(pose: Pose, p: np.ndarray, f: float, moving_attitude: bool) -> np.ndarray:
    """(m, 2, 3): u = cx + f X/Z, v = cy + f Y/Z with (X, Y, Z) = C (p - r); C fixed (known attitude)."""
    if moving_attitude:
        raise NotImplementedError("analytic Jacobian of the pinhole camera with attitude='nadir'; use numerical")
    pc = (p - pose.r) @ pose.C.T
    X, Y, Z = pc[:, 0], pc[:, 1], pc[:, 2]
    # d pc / d r = -C
    du = f * (-pose.C[0][None, :] / Z[:, None] + (X / Z**2)[:, None] * pose.C[2][None, :])
    dv = f * (-pose.C[1][None, :] / Z[:, None] + (Y / Z**2)[:, None] * pose.C[2][None, :])
    return np.stack([du, dv], axis=1)


def altitude_h(x: np.ndarray, radius: float = R_MOON) -> np.ndarray:
    return np.array([np.linalg.norm(x[3:6]) - radius])


def altitude_H(x: np.ndarray) -> np.ndarray:
    H = np.zeros((1, len(x)))
    H[0, 3:6] = x[3:6] / np.linalg.norm(x[3:6])
    return H


def decorrelation_factor(rho: float, n: float | None = None) -> float:
    """Variance inflation of the mean of n AR(1) errors of coefficient rho against n white ones:
    1 + 2 sum_{k<n} (1 - k/n) rho^k, which is (1 + rho) / (1 - rho) for n -> inf (n None) and n for rho -> 1
    -- an error can stay correlated over no more frames than its crater stays in view (n)."""
    if not 0.0 <= rho < 1.0:
        raise ValueError(f"AR(1) coefficient rho={rho}: expected 0 <= rho < 1")
    if n is None or not np.isfinite(n):
        return (1.0 + rho) / (1.0 - rho)
    k = np.arange(1, max(int(round(n)), 1))
    return float(1.0 + 2.0 * np.sum((1.0 - k / n) * rho**k))

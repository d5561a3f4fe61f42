"""Textbook extended Kalman filter, in filterpy's names: x, P, F, Q, H, R, K, y, S.

Small pure functions; the motion and measurement models are passed in as callables (or matrices).
The covariance update is Joseph's form, which keeps P symmetric positive definite under round-off and
with a suboptimal gain (adaptive R).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass
class Innovation:
    y: np.ndarray  # z - h(x)
    S: np.ndarray  # H P H' + R
    nis: float  # y' S^-1 y (normalised innovation squared)
    scale: float = 1.0  # the factor R was inflated by (adaptive R), 1 when not


def predict(x: np.ndarray, P: np.ndarray, f: Callable, F: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """x <- f(x), P <- F P F' + Q."""
    return f(x), symmetrize(F @ P @ F.T + Q)


def innovation(x: np.ndarray, P: np.ndarray, z: np.ndarray, hx: np.ndarray, H: np.ndarray, R: np.ndarray) -> Innovation:
    y = z - hx
    S = H @ P @ H.T + R
    return Innovation(y=y, S=S, nis=float(y @ np.linalg.solve(S, y)))


def update(x: np.ndarray, P: np.ndarray, z: np.ndarray, hx: np.ndarray, H: np.ndarray, R: np.ndarray,
           adaptive: bool = False) -> tuple[np.ndarray, np.ndarray, Innovation]:  # fmt: skip
    """Kalman update with Joseph-form covariance. With `adaptive`, R is scaled by max(1, NIS / m) first
    (innovations larger than their predicted spread mean the model under-states the noise: trust the
    measurement less rather than diverge)."""
    inn = innovation(x, P, z, hx, H, R)
    if adaptive and len(z):
        inn.scale = max(1.0, inn.nis / len(z))
        if inn.scale > 1.0:
            R = R * inn.scale
            inn.S = H @ P @ H.T + R
    K = np.linalg.solve(inn.S, H @ P).T  # P H' S^-1 (S and P symmetric)
    x = x + K @ inn.y
    IKH = np.eye(len(x)) - K @ H
    P = IKH @ P @ IKH.T + K @ R @ K.T
    return x, symmetrize(P), inn


def symmetrize(P: np.ndarray) -> np.ndarray:
    return 0.5 * (P + P.T)


def is_spd(P: np.ndarray) -> bool:
    """Symmetric (as `symmetrize` keeps it) positive definite: a Cholesky factor exists."""
    try:
        np.linalg.cholesky(P)
    except np.linalg.LinAlgError:
        return False
    return bool(np.isfinite(P).all() and np.array_equal(P, P.T))


def nees(x: np.ndarray, P: np.ndarray, x_true: np.ndarray) -> float:
    """Normalised estimation error squared: ~ chi-square with len(x) dof when the filter is consistent."""
    e = x - x_true
    return float(e @ np.linalg.solve(P, e))

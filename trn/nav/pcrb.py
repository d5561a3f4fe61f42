"""Posterior Cramer-Rao bound for the filter's own problem: the same trajectory, motion model, process
noise and measurement geometry, linearised along the *truth* (Tichavsky et al. 1998 for additive
Gaussian noise). No unbiased estimator can do better on average; the Monte Carlo RMS is drawn against it.

Information form: J_k+1 = (Q + F J_k^-1 F')^-1 + H' R^-1 H, J_0 = P0^-1.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def pcrb(x_true: np.ndarray, P0: np.ndarray, F: Callable[[np.ndarray], np.ndarray], Q: np.ndarray,
         information: Callable[[int, np.ndarray], np.ndarray]) -> np.ndarray:  # fmt: skip
    """Bound covariances (N, 6, 6) after each frame's measurement. `information(k, x)` is H' R^-1 H of
    frame k at the true state x (zeros when nothing is measured)."""
    n = len(x_true)
    out = np.empty((n, 6, 6))
    J = np.linalg.inv(P0)
    for k in range(n):
        J = J + information(k, x_true[k])
        B = np.linalg.inv(J)
        out[k] = 0.5 * (B + B.T)
        if k + 1 < n:
            Fk = F(x_true[k])
            J = np.linalg.inv(Fk @ out[k] @ Fk.T + Q)
    return out

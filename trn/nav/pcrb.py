"""Posterior Cramer-Rao bound (Tichavsky, Muravchik & Nehorai 1998) for additive Gaussian noise and a
model linearised along the *truth*: a lower bound on the error covariance of any unbiased estimator of
the state from the same measurements.

Information recursion (filterpy's names), with F_k the transition from frame k to k+1 and
I_k = H_k' R_k^-1 H_k the information of frame k's measurements:

    J_0 = P0^-1 + I_0,    J_k+1 = (F_k J_k^-1 F_k' + Q_k)^-1 + I_k+1,    bound_k = J_k^-1.

With Q = 0 (a truth without process noise) the first term is F_k^-T J_k F_k^-1: information is carried
forward and never forgotten. What the recursion assumes -- the truth's dynamics, which measurements,
their noise -- is decided by the caller that builds F, Q and I; `trn.sim.bound` builds them for the
simulated navigation system and says so.
"""

from __future__ import annotations

import numpy as np


def pcrb(P0: np.ndarray, F: np.ndarray, information: np.ndarray, Q: np.ndarray | None = None) -> np.ndarray:
    """Bound covariances (N, n, n) after each frame's measurement.

    P0: prior covariance (n, n); F: transitions (N-1, n, n); information: H' R^-1 H per frame (N, n, n),
    zeros where nothing is measured; Q: process noise, None (none), (n, n) or (N-1, n, n)."""
    F, info = np.asarray(F, dtype=float), np.asarray(information, dtype=float)
    n = len(info)
    if F.shape[0] != max(n - 1, 0):
        raise ValueError(f"pcrb: {F.shape[0]} transitions for {n} frames (expected {n - 1})")
    Qs = np.zeros_like(F) if Q is None else np.broadcast_to(np.asarray(Q, dtype=float), F.shape)
    out = np.empty_like(info)
    J = np.linalg.inv(P0) + info[0]
    for k in range(n):
        B = np.linalg.inv(J)
        out[k] = 0.5 * (B + B.T)
        if k + 1 < n:
            J = np.linalg.inv(F[k] @ out[k] @ F[k].T + Qs[k]) + info[k + 1]
    return out

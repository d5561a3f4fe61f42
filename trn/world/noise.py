"""Seamless fractal noise on the sphere: value noise evaluated at 3D points, so tiles meet without
seams and features stay isotropic at the poles (no equirectangular stretching)."""

from __future__ import annotations

import numpy as np

_P1, _P2, _P3 = np.uint64(0x9E3779B185EBCA87), np.uint64(0xC2B2AE3D27D4EB4F), np.uint64(0x165667B19E3779F9)


def _mix(h: np.ndarray) -> np.ndarray:
    """uint64 lattice hash -> value in [-1, 1) (a splitmix64-style finaliser)."""
    with np.errstate(over="ignore"):
        h = h ^ (h >> np.uint64(29))
        h = h * np.uint64(0xBF58476D1CE4E5B9)
        h = h ^ (h >> np.uint64(32))
    return (h >> np.uint64(11)).astype(np.float64) * (2.0 / float(1 << 53)) - 1.0


def value_noise(p: np.ndarray, seed: int) -> np.ndarray:
    """Smooth noise in [-1, 1] at points p (..., 3) on a unit lattice (trilinear, smoothstep-weighted)."""
    base = np.floor(p)
    f = p - base
    w = f * f * (3.0 - 2.0 * f)
    i = base.astype(np.int64).view(np.uint64)
    salt = np.uint64((seed * 0x27D4EB2F165667C5) % (1 << 64))
    with np.errstate(over="ignore"):  # per-axis hash terms, shared by the 8 corners
        hx = [(i[..., 0] + np.uint64(d)) * _P1 ^ salt for d in (0, 1)]
        hy = [(i[..., 1] + np.uint64(d)) * _P2 for d in (0, 1)]
        hz = [(i[..., 2] + np.uint64(d)) * _P3 for d in (0, 1)]
    wx = [1.0 - w[..., 0], w[..., 0]]
    wy = [1.0 - w[..., 1], w[..., 1]]
    wz = [1.0 - w[..., 2], w[..., 2]]
    out = np.zeros(p.shape[:-1])
    for dx in (0, 1):
        for dy in (0, 1):
            hxy, wxy = hx[dx] ^ hy[dy], wx[dx] * wy[dy]
            for dz in (0, 1):
                out += wxy * wz[dz] * _mix(hxy ^ hz[dz])
    return out


def fractal(
    unit: np.ndarray, radius_km: float, longest_km: float, shortest_km: float, hurst: float, seed: int
) -> np.ndarray:
    """Sum of octaves from `longest_km` down to `shortest_km` wavelength, amplitude ~ wavelength^hurst,
    normalised so the longest octave has unit amplitude."""
    out = np.zeros(unit.shape[:-1])
    wavelength, octave = longest_km, 0
    while wavelength >= shortest_km:
        out += (wavelength / longest_km) ** hurst * value_noise(unit * (radius_km / wavelength), seed + 7919 * octave)
        wavelength /= 2.0
        octave += 1
    return out

"""The lunar crater production function: how many craters of each size a surface accumulates.

Neukum, Ivanov & Hartmann (2001), "Cratering records in the inner solar system", Space Sci. Rev. 96,
55-86, Table 1 ("new" N(D) polynomial, valid 0.01 km <= D <= 300 km):

    log10 N(D) = a0 + sum_{n=1..11} a_n (log10 D)^n,   N = cumulative craters >= D per km^2,

with a0 normalising a 1 Gyr surface. trn keeps the *shape* and rescales it so N(>= 1 km) equals a
configured density (Robbins 2018 averages about 0.03 per km^2; highlands denser than maria).
"""

from __future__ import annotations

import numpy as np

NPF_COEFFICIENTS = np.array(
    [
        -3.0876,
        -3.557528,
        0.781027,
        1.021521,
        -0.156012,
        -0.444058,
        0.019977,
        0.086850,
        -0.005874,
        -0.006809,
        8.25e-4,
        5.54e-5,
    ]
)


def npf_log10(d_km: np.ndarray | float) -> np.ndarray:
    x = np.log10(np.asarray(d_km, dtype=float))
    return np.polynomial.polynomial.polyval(x, NPF_COEFFICIENTS)


def cumulative_density(d_km, n1_per_km2: float) -> np.ndarray:
    """Craters >= d_km per km^2 on a surface with N(>= 1 km) = n1_per_km2."""
    return n1_per_km2 * 10.0 ** (npf_log10(d_km) - npf_log10(1.0))


def cumulative_slope(d_min_km: float, d_max_km: float) -> float:
    """The mean log-log slope of N(>= D) between two diameters (about -2.2 over 2-5 km)."""
    return float((npf_log10(d_max_km) - npf_log10(d_min_km)) / (np.log10(d_max_km) - np.log10(d_min_km)))


def sample_diameters(n: int, d_min_km: float, d_max_km: float, rng: np.random.Generator) -> np.ndarray:
    """n diameters distributed as the production function between d_min and d_max (inverse CDF)."""
    grid = np.geomspace(d_min_km, d_max_km, 2048)
    cum = cumulative_density(grid, 1.0)
    p = (cum[0] - cum) / (cum[0] - cum[-1])  # P(D <= grid), increasing from 0 to 1
    return np.interp(rng.uniform(0.0, 1.0, n), p, grid)


def equilibrium_density(d_km, n1_per_km2: float) -> np.ndarray:
    """Craters >= d_km per km^2 on a saturated surface, N(>= D) = n1 D^-2 (Trask 1966: n1 = 10^-1.1)."""
    return n1_per_km2 * np.asarray(d_km, dtype=float) ** -2.0


def sample_equilibrium_diameters(n: int, d_min_km: float, d_max_km: float, rng: np.random.Generator) -> np.ndarray:
    """n diameters distributed as the equilibrium curve N(>= D) ~ D^-2 between d_min and d_max (inverse CDF;
    Trask 1966, trn.world.scene.EQUILIBRIUM_K): a saturated surface, flatter than the production function."""
    lo, hi = d_min_km**-2.0, d_max_km**-2.0
    return (lo - rng.uniform(0.0, 1.0, n) * (lo - hi)) ** -0.5

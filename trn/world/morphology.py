"""Crater shapes from published lunar depth/diameter relations, as height profiles h(x) of the radial
distance x = r / R (R the rim radius), in metres, for a crater of diameter D (km).

- Simple craters (D below the transition, ~15 km): bowl of depth d = 0.196 D^1.010 and rim height
  h_r = 0.036 D^1.014 (Pike 1977, "Size-dependence in the shape of fresh impact craters on the Moon").
- Complex craters: d = 1.044 D^0.301, h_r = 0.236 D^0.399, flat floor of diameter D_f = 0.187 D^1.249
  (Pike 1977), central peak of height 0.0049 D^1.297 (Hale & Grieve 1982), terraced walls.
- Ejecta blanket: thickness h_r x^-3 beyond the rim (McGetchin et al. 1973), fading out by x = 3.
- Degradation k in [0, 1]: depth and rim shrink, the rim rounds off and the bowl widens (old craters).
"""

from __future__ import annotations

import numpy as np

EJECTA_EXTENT = 3.0  # in rim radii


def smoothstep(e0: float, e1: float, x: np.ndarray) -> np.ndarray:
    t = np.clip((x - e0) / (e1 - e0), 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)


def dimensions(d_km: float, transition_km: float = 15.0) -> dict[str, float]:
    """Depth, rim height, floor fraction and central-peak height (m) of a fresh crater."""
    if d_km < transition_km:
        return {"depth": 196.0 * d_km**1.010, "rim": 36.0 * d_km**1.014, "floor": 0.0, "peak": 0.0}
    floor = min(0.187 * d_km**1.249 / d_km, 0.75)
    return {"depth": 1044.0 * d_km**0.301, "rim": 236.0 * d_km**0.399, "floor": floor, "peak": 4.9 * d_km**1.297}


def profile(x: np.ndarray, d_km: float, degradation: float = 0.0, transition_km: float = 15.0) -> np.ndarray:
    """Height (m) relative to the pre-impact surface at normalised radius x (>= 0)."""
    dim = dimensions(d_km, transition_km)
    k = float(np.clip(degradation, 0.0, 1.0))
    depth, rim = dim["depth"] * (1.0 - 0.65 * k), dim["rim"] * (1.0 - 0.8 * k)
    h = np.zeros_like(x, dtype=float)
    inside = x < 1.0
    xi = x[inside]
    if dim["floor"] > 0:  # complex: flat floor, terraced wall, central peak
        f = dim["floor"]
        s = np.clip((xi - f) / (1.0 - f), 0.0, 1.0)
        steps = 4 if d_km > 30 else 2
        terraced = (np.floor(s * steps) + smoothstep(0.55, 1.0, (s * steps) % 1.0)) / steps
        s = (1.0 - 0.4 * (1 - k)) * s + 0.4 * (1 - k) * terraced  # terraces fade with degradation
        wall = -depth + (depth + rim) * s**1.6
        peak = dim["peak"] * (1.0 - 0.7 * k) * np.exp(-0.5 * (xi / (0.22 * f + 0.05)) ** 2)
        h[inside] = wall + peak
    else:  # simple: parabolic bowl up to the rim crest
        h[inside] = -depth + (depth + rim) * xi**2
    out = ~inside
    xo = x[out]
    h[out] = rim * xo**-3.0 * (1.0 - smoothstep(0.6 * EJECTA_EXTENT, EJECTA_EXTENT, xo))
    if k > 0:  # rounded, infilled: blend towards a Gaussian depression of the same (reduced) depth
        soft = -depth * 0.8 * np.exp(-0.5 * (x / 0.55) ** 2) + rim * 0.6 * np.exp(-0.5 * ((x - 1.0) / 0.35) ** 2)
        h = (1.0 - 0.8 * k) * h + 0.8 * k * soft
    return h


def erase_weight(x: np.ndarray) -> np.ndarray:
    """How much of the older terrain a crater replaces: all of it inside the rim, none beyond 1.4 R
    (the ejecta blanket drapes the old surface instead)."""
    return 1.0 - smoothstep(0.95, 1.4, x)

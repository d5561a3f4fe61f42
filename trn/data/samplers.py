"""Where the frames of a dataset are taken: random places on the sphere (an orbit: `trn.nav.dynamics.truth_orbit`).

Each sampler returns one row per frame: frame, t (s), lat/lon (deg), alt_km, and the Moon-fixed
position x, y, z (m) and velocity vx, vy, vz (m/s).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from trn.geo.frames import latlonalt_to_xyz, xyz_to_latlonalt


def _frames(t, r, v) -> pd.DataFrame:
    lat, lon, alt = xyz_to_latlonalt(r)
    return pd.DataFrame(
        {
            "frame": np.arange(len(r)),
            "t": t,
            "lat": np.degrees(lat),
            "lon": np.degrees(lon),
            "alt_km": alt / 1e3,
            "x": r[:, 0], "y": r[:, 1], "z": r[:, 2],
            "vx": v[:, 0], "vy": v[:, 1], "vz": v[:, 2],
        }
    )  # fmt: skip


def uniform_sphere(
    n: int,
    lat_range_deg: tuple[float, float] = (-90.0, 90.0),
    altitude_km: float = 100.0,
    seed: int = 0,
    lon_range_deg: tuple[float, float] = (-180.0, 180.0),
    exclude_lon_deg: tuple[float, float] | None = None,
) -> pd.DataFrame:
    """n places uniform in area (not in lat/lon, so no clustering at the poles) within a latitude band
    and a longitude range, optionally outside a longitude band (terrain held out for testing)."""
    lo, hi = np.radians(sorted(lat_range_deg))
    w, e = sorted(lon_range_deg)
    if exclude_lon_deg is not None:
        x0, x1 = sorted(exclude_lon_deg)
        if x0 <= w and x1 >= e:
            raise ValueError(f"exclude_lon_deg={list(exclude_lon_deg)} leaves nothing of lon_range_deg={[w, e]}")
    rng = np.random.default_rng(seed)
    lat = np.arcsin(rng.uniform(np.sin(lo), np.sin(hi), n))
    lon_deg = rng.uniform(w, e, n)
    if exclude_lon_deg is not None:  # redraw the longitudes that fall in the held-out band
        bad = (lon_deg >= x0) & (lon_deg <= x1)
        while bad.any():
            lon_deg[bad] = rng.uniform(w, e, int(bad.sum()))
            bad = (lon_deg >= x0) & (lon_deg <= x1)
    lon = np.radians(lon_deg)
    r = latlonalt_to_xyz(lat, lon, altitude_km * 1e3)
    return _frames(np.zeros(n), r, np.zeros_like(r))

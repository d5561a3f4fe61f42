"""The closed-form circular orbit: the reference `trn.nav.dynamics.truth_orbit` (the one orbit generator
of the package, numerically integrated) is checked against."""

from __future__ import annotations

import numpy as np
import pandas as pd

from trn.data.samplers import _frames
from trn.geo.constants import GM_MOON, OMEGA_MOON, R_MOON
from trn.geo.frames import orbit_plane


def circular_orbit(
    n: int,
    dt_s: float = 1.0,
    altitude_km: float = 100.0,
    inclination_deg: float = 90.0,
    raan_deg: float = 0.0,
    arg_lat0_deg: float = 0.0,
    moon_rotation: bool = True,
) -> pd.DataFrame:
    """A circular Keplerian orbit sampled every dt_s, expressed in the rotating Moon-fixed frame
    (the Moon turns under the orbit unless moon_rotation=false). The paper's test sequence: 100 km
    altitude, constant time step."""
    a = R_MOON + altitude_km * 1e3
    n_mean = np.sqrt(GM_MOON / a**3)
    t = np.arange(n) * dt_s
    u = np.radians(arg_lat0_deg) + n_mean * t
    node, in_plane = orbit_plane(inclination_deg, raan_deg)
    r_i = a * (np.cos(u)[:, None] * node + np.sin(u)[:, None] * in_plane)
    v_i = a * n_mean * (-np.sin(u)[:, None] * node + np.cos(u)[:, None] * in_plane)
    if not moon_rotation:
        return _frames(t, r_i, v_i)
    th = -OMEGA_MOON * t  # inertial -> Moon-fixed: rotate by -omega t about z
    c, s = np.cos(th), np.sin(th)
    rot = lambda w: np.stack([c * w[:, 0] - s * w[:, 1], s * w[:, 0] + c * w[:, 1], w[:, 2]], axis=1)  # noqa: E731
    r_f = rot(r_i)
    omega = np.array([0.0, 0.0, OMEGA_MOON])
    v_f = rot(v_i) - np.cross(omega, r_f)  # velocity seen in the rotating frame
    return _frames(t, r_f, v_f)

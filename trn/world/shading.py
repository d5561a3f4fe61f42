"""Sun shading of a DEM: a lunar photometric function plus cast shadows (the strongest crater cue at
the WAC mosaic's oblique illumination).

Photometry: the lunar-Lambert mix  I = A [(1 - L) mu0 + 2 L mu0 / (mu0 + mu)]  (McEwen 1991), i.e.
Lambert blended with Lommel-Seeliger; mu0 = cos(incidence), mu = cos(emission), nadir view.
"""

from __future__ import annotations

import numpy as np

from trn.geo.constants import R_MOON


def sun_vector(azimuth_deg: float, elevation_deg: float) -> np.ndarray:
    """Direction to the sun in local (east, north, up); azimuth clockwise from north."""
    az, el = np.radians(azimuth_deg), np.radians(elevation_deg)
    return np.array([np.cos(el) * np.sin(az), np.cos(el) * np.cos(az), np.sin(el)])


def lunar_lambert(dz_de: np.ndarray, dz_dn: np.ndarray, sun_enu: np.ndarray, albedo, L: float = 0.7) -> np.ndarray:
    """Radiance of terrain with slopes dz/d(east), dz/d(north), seen from straight above."""
    norm = np.sqrt(dz_de**2 + dz_dn**2 + 1.0)
    mu0 = (-dz_de * sun_enu[0] - dz_dn * sun_enu[1] + sun_enu[2]) / norm
    mu = 1.0 / norm
    mu0c = np.clip(mu0, 0.0, None)
    return albedo * ((1.0 - L) * mu0c + 2.0 * L * mu0c / (mu0c + mu))


def cast_shadows(
    dem: np.ndarray,
    toward_sun_px: tuple,
    step_m,
    elevation_deg: float,
    max_steps: int,
    radius: float = R_MOON,
) -> np.ndarray:
    """Pixels whose line of sight to the sun is blocked by terrain.

    Marches from every pixel toward the sun by `toward_sun_px` = (columns, rows) per step, covering
    `step_m` metres of ground per step. The column step may be a column vector (one value per row) for
    equirectangular grids, where a ground step spans more columns towards the poles. The ray rises by
    tan(elevation) per metre and the sphere curves away beneath it.
    """
    h, w = dem.shape
    tan_el = np.tan(np.radians(elevation_deg))
    finite = np.where(np.isfinite(dem), dem, -np.inf)
    relief = np.nanmax(dem) - np.nanmin(dem) if np.isfinite(dem).any() else 0.0
    shadow = np.zeros(dem.shape, bool)
    step_m = np.asarray(step_m, dtype=float)
    dc_step, dr_step = toward_sun_px
    per_row = np.ndim(dc_step) > 0
    cols = np.arange(w)[None, :]
    for k in range(1, max_steps + 1):
        s = k * step_m
        rise = s * tan_el + s * s / (2.0 * radius)
        if np.min(rise) > relief:
            break
        if per_row:  # row-dependent column shift, no row shift
            dc = np.rint(k * np.asarray(dc_step, float)).astype(np.int64).reshape(-1, 1)
            idx = cols + dc
            valid = (idx >= 0) & (idx < w)
            shifted = np.where(valid, np.take_along_axis(finite, np.clip(idx, 0, w - 1), axis=1), -np.inf)
        else:
            dc, dr = int(round(k * dc_step)), int(round(k * dr_step))
            if abs(dc) >= w or abs(dr) >= h:
                break
            shifted = np.full(dem.shape, -np.inf)
            src = finite[max(dr, 0) : h + min(dr, 0), max(dc, 0) : w + min(dc, 0)]
            shifted[max(-dr, 0) : h + min(-dr, 0), max(-dc, 0) : w + min(-dc, 0)] = src
        shadow |= shifted > dem + rise
    return shadow

"""The synthetic Moon's crater list: the real LROC (5-20 km, +-60 deg) and Head (>= 20 km) craters at
their real places, plus craters drawn from the production function where the real catalogs are
incomplete -- from the minimum diameter up to 5 km everywhere, and 5-20 km beyond +-60 deg -- with a
density that follows the terrain (highlands denser than maria). Written in the Robbins 2018 columns."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from trn.atomic import atomic_write
from trn.data.catalog import read_head, read_lroc
from trn.data.catalog.loaders import ROBBINS_COLUMNS
from trn.geo.constants import R_MOON
from trn.geo.frames import unit_to_latlon
from trn.world.production import (
    cumulative_density,
    equilibrium_density,
    sample_diameters,
    sample_equilibrium_diameters,
)

MOON_AREA_KM2 = 4 * np.pi * (R_MOON / 1e3) ** 2


def _uniform_points(n: int, rng: np.random.Generator, lat_min_abs: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """n points uniform in area with |lat| >= lat_min_abs (degrees)."""
    z = rng.uniform(np.sin(np.radians(lat_min_abs)), 1.0, n) * rng.choice([-1.0, 1.0], n)
    phi = rng.uniform(-np.pi, np.pi, n)
    s = np.sqrt(1 - z**2)
    lat, lon = unit_to_latlon(np.stack([s * np.cos(phi), s * np.sin(phi), z], axis=-1))
    return np.degrees(lat), np.degrees(lon)


def draw_craters(
    d_min: float,
    d_max: float,
    n1_highland: float,
    n1_mare: float,
    highlandness,
    rng: np.random.Generator,
    lat_min_abs: float = 0.0,
    shape: str = "production",
) -> pd.DataFrame:
    """Craters with D in [d_min, d_max): positions by rejection sampling against the terrain's density
    N(>= 1 km) = n1_mare + (n1_highland - n1_mare) * highlandness(lat, lon), sizes by `shape`: the
    production function's (trn.world.production), or "equilibrium" -- the maria's n1_mare keeps the
    production shape, the highlands' excess over it follows the equilibrium curve N(>= D) ~ D^-2 (Trask
    1966), so a highland surface of n1_highland = 10^-1.1 is near equilibrium at every drawn size."""
    checked_shape(shape)
    if shape == "equilibrium":
        mare = _draw(d_min, d_max, n1_mare, lambda la, lo: np.full_like(la, n1_mare), rng, lat_min_abs,
                     SHAPES["production"])  # fmt: skip
        excess = _draw(d_min, d_max, n1_highland - n1_mare, lambda la, lo: (n1_highland - n1_mare)
                       * highlandness(la, lo), rng, lat_min_abs, SHAPES["equilibrium"])  # fmt: skip
        return pd.concat([mare, excess], ignore_index=True)
    return _draw(d_min, d_max, max(n1_highland, n1_mare), lambda la, lo: n1_mare + (n1_highland - n1_mare)
                 * highlandness(la, lo), rng, lat_min_abs, SHAPES["production"])  # fmt: skip


#: The size distributions of `world.small_craters.shape`: each its cumulative density N(>= D; n1) per km^2
#: and its sampler of diameters.
SHAPES = {
    "production": (cumulative_density, sample_diameters),
    "equilibrium": (equilibrium_density, sample_equilibrium_diameters),
}


def checked_shape(shape: str) -> str:
    """`world.small_craters.shape`, refused unless one of SHAPES."""
    if shape not in SHAPES:
        raise ValueError(f"world.small_craters.shape={shape!r}: expected one of {sorted(SHAPES)}")
    return shape


def _draw(d_min, d_max, n1_max, n1_at, rng, lat_min_abs, shape) -> pd.DataFrame:
    """Rejection sampling: uniform points at the densest N(>= 1 km) n1_max, kept with n1_at(lat, lon) / n1_max."""
    if d_min >= d_max or n1_max <= 0:
        return pd.DataFrame({"lat": [], "lon": [], "diameter_km": []})
    cumulative, sizes = shape
    area = MOON_AREA_KM2 * (1.0 - np.sin(np.radians(lat_min_abs)))
    per_km2 = cumulative(d_min, n1_max) - cumulative(d_max, n1_max)
    n = rng.poisson(per_km2 * area)
    lat, lon = _uniform_points(n, rng, lat_min_abs)
    keep = rng.uniform(0.0, n1_max, n) < n1_at(lat, lon)
    return pd.DataFrame({"lat": lat[keep], "lon": lon[keep], "diameter_km": sizes(int(keep.sum()), d_min, d_max, rng)})


def world_craters(
    lroc_path: str | Path,
    head_path: str | Path,
    highlandness,
    seed: int,
    min_diameter_km: float = 2.0,
    n1_highland: float = 0.035,
    n1_mare: float = 0.008,
    lroc_lat_limit: float = 60.0,
    shape: str = "production",
) -> pd.DataFrame:
    """All craters of the world, oldest first, with id, lat, lon, diameter_km, degradation, source."""
    rng = np.random.default_rng(seed)
    real = pd.concat([read_lroc(lroc_path).assign(source="lroc"), read_head(head_path).assign(source="head")])
    small = draw_craters(min_diameter_km, 5.0, n1_highland, n1_mare, highlandness, rng, shape=shape)
    small = small.assign(source="npf")
    polar = draw_craters(
        max(5.0, min_diameter_km), 20.0, n1_highland, n1_mare, highlandness, rng, lroc_lat_limit, shape
    )
    synthetic = pd.concat([small, polar.assign(source="npf_polar")], ignore_index=True)
    synthetic["id"] = [f"S{i:07d}" for i in range(len(synthetic))]
    craters = pd.concat([real[["id", "lat", "lon", "diameter_km", "source"]], synthetic], ignore_index=True)
    # Age: uniform, big basins tend to be old. Degradation follows age, with scatter.
    age = rng.uniform(0.0, 1.0, len(craters)) * np.where(craters["diameter_km"] > 50, 0.6, 1.0)
    craters["degradation"] = np.clip((1.0 - age) * 0.9 + rng.normal(0, 0.08, len(craters)), 0.0, 1.0)
    craters["age_rank"] = np.argsort(np.argsort(age))  # 0 = oldest, drawn first
    return craters.sort_values("age_rank").reset_index(drop=True)


def reference_offsets(craters: pd.DataFrame, transition_km: float = 15.0, max_draw_km: float = 300.0) -> np.ndarray:
    """For each crater, the height (m), relative to the base terrain, that older craters at least twice
    its size had already given the ground at its center: a small crater on a big crater's floor forms at
    the floor's level, not at the region's pre-impact level. Applied with the tiles' own rule, oldest
    first; global and deterministic, so every tile agrees on it."""
    from scipy.spatial import cKDTree

    from trn.geo.frames import latlon_to_unit
    from trn.world.morphology import EJECTA_EXTENT, erase_weight, profile

    unit = latlon_to_unit(np.radians(craters["lat"].to_numpy()), np.radians(craters["lon"].to_numpy()))
    d = craters["diameter_km"].to_numpy()
    age = craters["age_rank"].to_numpy()
    k = craters["degradation"].to_numpy()
    tree = cKDTree(unit)
    offsets = np.zeros(len(craters))
    r_moon_km = R_MOON / 1e3
    order = np.argsort(age, kind="stable")
    for j in order[(d[order] >= 2 * d.min()) & (d[order] <= max_draw_km)]:
        reach = EJECTA_EXTENT * d[j] / 2 / r_moon_km
        near = np.asarray(tree.query_ball_point(unit[j], 2 * np.sin(reach / 2)), dtype=np.int64)
        near = near[(d[near] * 2 <= d[j]) & (age[near] > age[j])]
        if len(near):
            x = np.linalg.norm(unit[near] - unit[j], axis=1) * r_moon_km / (d[j] / 2)
            z = offsets[near]
            offsets[near] = z + erase_weight(x) * (offsets[j] - z) + profile(x, d[j], k[j], transition_km)
    return offsets


def write_robbins_csv(craters: pd.DataFrame, path: str | Path) -> Path:
    """The world's catalog in the Robbins 2018 layout (longitudes 0-360 E; no ellipse fits)."""
    out = pd.DataFrame({c: pd.Series(np.nan, index=craters.index) for c in ROBBINS_COLUMNS})
    out["CRATER_ID"] = craters["id"].to_numpy()
    out["LAT_CIRC_IMG"] = craters["lat"].round(6).to_numpy()
    out["LON_CIRC_IMG"] = (craters["lon"] % 360.0).round(6).to_numpy()
    out["DIAM_CIRC_IMG"] = craters["diameter_km"].round(5).to_numpy()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as tmp:
        out.to_csv(tmp, index=False)
    return path


def rim_erased_fraction(craters: pd.DataFrame, rows: np.ndarray | None = None, min_size_ratio: float = 0.3,
                        max_draw_km: float = 300.0, n_points: int = 72) -> np.ndarray:  # fmt: skip
    """For each crater (`rows` of `craters`, all by default): the fraction of its rim that lies inside a
    younger crater at least `min_size_ratio` its diameter and drawn by the tiles (<= max_draw_km: larger
    basins come from the LOLA DEM), within 0.95 of that crater's radius, where the tiles' `erase_weight`
    replaces the older terrain whole. A crater whose rim is mostly erased this way leaves little to see in
    the DEM, yet a catalog of every drawn crater still lists it, where a real catalog lists only what a
    mapper could trace (issue 15: most of the faint catalog craters of the held-out band are such craters).

    Found from the erasers' side, in one tree query: an eraser of diameter D can reach the rims of craters
    up to D / min_size_ratio across, so within (0.95 / 2 + 1 / (2 min_size_ratio)) D of its centre."""
    from scipy.spatial import cKDTree

    from trn.geo.frames import latlon_to_unit

    r_km = R_MOON / 1e3
    unit = latlon_to_unit(np.radians(craters["lat"].to_numpy()), np.radians(craters["lon"].to_numpy()))
    d, age = craters["diameter_km"].to_numpy(float), craters["age_rank"].to_numpy()
    n = len(craters)
    wanted = np.zeros(n, bool)
    wanted[np.arange(n) if rows is None else np.asarray(rows, np.int64)] = True
    erased = np.zeros((n, n_points), bool)
    erasers = np.flatnonzero(d <= max_draw_km)
    if len(erasers):
        reach = (0.95 / 2 + 1 / (2 * min_size_ratio)) * d[erasers] / r_km
        near = cKDTree(unit).query_ball_point(unit[erasers], 2 * np.sin(np.minimum(reach, np.pi) / 2))
        i = np.repeat(erasers, [len(x) for x in near])
        j = np.concatenate([np.asarray(x, np.int64) for x in near]) if len(i) else np.zeros(0, np.int64)
        keep = wanted[j] & (age[i] > age[j]) & (d[i] >= min_size_ratio * d[j])
        i, j = i[keep], j[keep]
        # each crater's rim: n_points on the sphere around its centre (a local east/north basis)
        east = np.cross([0.0, 0.0, 1.0], unit)
        norm = np.linalg.norm(east, axis=1, keepdims=True)
        east = np.where(norm > 1e-9, east / np.maximum(norm, 1e-12), [1.0, 0.0, 0.0])
        north = np.cross(unit, east)
        t = np.linspace(0.0, 2.0 * np.pi, n_points, endpoint=False)
        for lo in range(0, len(i), 20000):  # pairs in chunks: (chunk, n_points, 3) at a time
            ii, jj = i[lo : lo + 20000], j[lo : lo + 20000]
            rad = (d[jj] / 2 / r_km)[:, None, None]
            ring = np.cos(t)[None, :, None] * east[jj][:, None] + np.sin(t)[None, :, None] * north[jj][:, None]
            rim = unit[jj][:, None] + rad * ring
            inside = np.linalg.norm(rim - unit[ii][:, None], axis=2) * r_km < 0.95 * d[ii][:, None] / 2
            np.logical_or.at(erased, jj, inside)
    out = erased.mean(axis=1)
    return out if rows is None else out[np.asarray(rows, np.int64)]

"""One tile of the synthetic Moon: base terrain, craters in age order, roughness, albedo, shading.

Every value is a function of global position and of the world's parameters only, so a tile is the
same whichever process builds it and whenever: tiles meet without seams and build in parallel.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np
import pandas as pd
import rasterio
from rasterio.transform import from_origin
from scipy.ndimage import map_coordinates

from trn.atomic import atomic_write
from trn.data.catalog.index import CraterIndex
from trn.data.maps import GeoTiffMap
from trn.geo.constants import MOON_GEOGRAPHIC, R_MOON
from trn.geo.frames import latlon_to_unit
from trn.world.morphology import EJECTA_EXTENT, erase_weight, profile, smoothstep
from trn.world.noise import fractal
from trn.world.shading import cast_shadows, lunar_lambert, sun_vector

SHADED_GAIN = 220.0  # radiance -> DN of the uint8 mosaic (flat terrain at 20 deg sun ~ 100 DN)
LAYERS = {"dem": "float32", "albedo": "float32", "shaded": "uint8"}


@dataclass(frozen=True)
class TileSpec:
    """What a worker needs to build any tile (picklable)."""

    folder: str
    seed: int
    ppd: int  # pixels per degree
    tile_deg: int
    base_dem: str  # prepared inputs (GeoTIFFs) and the crater table (parquet)
    base_albedo: str
    craters: str
    transition_km: float
    max_draw_diameter_km: float
    relief_amplitude_m: float
    roughness_amplitude_m: float
    hurst: float
    roughness_shortest_km: float
    sun_azimuth_deg: float
    sun_elevation_deg: float
    lunar_lambert_L: float
    fresh_ejecta_brightening: float

    @property
    def width(self) -> int:
        return 360 * self.ppd

    @property
    def height(self) -> int:
        return 180 * self.ppd

    @property
    def tile_px(self) -> int:
        return self.tile_deg * self.ppd

    @property
    def n_tiles(self) -> tuple[int, int]:
        return 180 // self.tile_deg, 360 // self.tile_deg

    def tile_path(self, layer: str, tr: int, tc: int) -> Path:
        return Path(self.folder) / "tiles" / f"{layer}_{tr:02d}_{tc:02d}.tif"


@lru_cache(maxsize=4)
def _inputs(base_dem: str, base_albedo: str, craters: str):
    table = pd.read_parquet(craters)
    return GeoTiffMap(base_dem), GeoTiffMap(base_albedo), table, CraterIndex(table)


def base_height(spec: TileSpec, lat_deg, lon_deg, unit) -> np.ndarray:
    """Long-wavelength terrain: the (blurred) LOLA DEM plus 5-200 km fractal relief."""
    dem, albedo, _, _ = _inputs(spec.base_dem, spec.base_albedo, spec.craters)
    highland = _highlandness(albedo.sample(lat_deg, lon_deg))
    relief = fractal(unit, R_MOON / 1e3, 200.0, 5.0, spec.hurst, spec.seed)
    return dem.sample(lat_deg, lon_deg) + spec.relief_amplitude_m * (0.4 + 0.6 * highland) * relief


def _coarse(fn, lat: np.ndarray, lon: np.ndarray, step: int) -> np.ndarray:
    """fn(lat_grid, lon_grid, unit_grid) evaluated every `step` pixels and interpolated bilinearly:
    for fields with no detail finer than a few pixels (the 5-200 km relief), 1/step^2 of the work."""
    rows = np.append(np.arange(0, len(lat), step), len(lat) - 1)
    cols = np.append(np.arange(0, len(lon), step), len(lon) - 1)
    lat_c, lon_c = np.meshgrid(lat[rows], lon[cols], indexing="ij")
    coarse = fn(lat_c, lon_c, latlon_to_unit(np.radians(lat_c), np.radians(lon_c)))
    r = np.interp(np.arange(len(lat)), rows, np.arange(len(rows)))
    c = np.interp(np.arange(len(lon)), cols, np.arange(len(cols)))
    rr, cc = np.meshgrid(r, c, indexing="ij")
    return map_coordinates(coarse, [rr, cc], order=1, mode="nearest")


def _highlandness(albedo: np.ndarray) -> np.ndarray:
    """0 on dark maria, 1 on bright highlands (albedo normalised to a median of 1)."""
    return smoothstep(0.75, 1.05, np.nan_to_num(albedo, nan=1.0))


def peak_rss_mb() -> float:
    """This process's peak resident memory (VmHWM: per process, unlike ru_maxrss, which a spawned
    child inherits from its parent on Linux)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmHWM:"):
                return float(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def build_tile(spec: TileSpec, tr: int, tc: int) -> float:
    """Build one tile's layers; returns the peak memory (MB) of the process that built it."""
    tp, ppd = spec.tile_px, spec.ppd
    _, albedo_in, table, index = _inputs(spec.base_dem, spec.base_albedo, spec.craters)
    lat_top = 90.0 - tr * spec.tile_deg
    lat_far = max(abs(lat_top), abs(lat_top - spec.tile_deg))
    # Halo: 2 rows for gradients; columns enough for the longest shadow, which is E-W (sun from E or W).
    px_m = np.pi * R_MOON / 180.0 / ppd
    # Longest shadow: 5 km of relief (a large crater's rim to floor); within 5 deg of a pole the
    # halo stops growing and shadows there may be cut short.
    shadow_m = 5000.0 / np.tan(np.radians(spec.sun_elevation_deg))
    halo_c = int(np.ceil(shadow_m / (px_m * np.cos(np.radians(min(lat_far, 85.0)))))) + 2
    halo_r = 2
    rows = np.arange(tr * tp - halo_r, (tr + 1) * tp + halo_r)
    cols = np.arange(tc * tp - halo_c, (tc + 1) * tp + halo_c)
    lat = np.clip(90.0 - (rows + 0.5) / ppd, -90.0, 90.0)
    lon = -180.0 + (cols + 0.5) / ppd
    lat_g, lon_g = np.meshgrid(lat, lon, indexing="ij")
    unit = latlon_to_unit(np.radians(lat_g), np.radians(lon_g))

    step = max(1, int(1.6 * ppd / 78))  # coarse grid of ~0.6 km * 4 for the >= 5 km relief
    z = _coarse(lambda la, lo, u: base_height(spec, la, lo, u), lat, lon, 4 * step)
    albedo = np.nan_to_num(albedo_in.sample(lat_g, lon_g), nan=1.0).astype(float)
    highland = _highlandness(albedo)

    # Craters touching the tile (with their ejecta), oldest first: each erases what is inside its rim.
    center = latlon_to_unit(np.radians(lat_top - spec.tile_deg / 2), np.radians(-180 + (tc + 0.5) * spec.tile_deg))
    tile_radius = np.radians(np.hypot(spec.tile_deg / 2, spec.tile_deg / 2 + halo_c / ppd) * 1.05)
    reach = np.radians(EJECTA_EXTENT * spec.max_draw_diameter_km / 2 / (np.pi * R_MOON / 180e3))
    cand = index.query_cone(center, tile_radius + reach)
    d_km = index.diameter_m[cand] / 1e3
    cand = cand[d_km <= spec.max_draw_diameter_km]
    ang = np.arccos(np.clip(index.unit[cand] @ center, -1, 1))
    influence = EJECTA_EXTENT * index.diameter_m[cand] / 2 / R_MOON
    cand = cand[ang <= tile_radius + influence]
    cand = cand[np.argsort(table["age_rank"].to_numpy()[cand])]
    lat_c, lon_c = table["lat"].to_numpy(), table["lon"].to_numpy()
    rings = _ring_references(spec, index.unit[cand], index.diameter_m[cand] / 2)
    rings = rings + table["ref_offset_m"].to_numpy()[cand]
    for i, ring in zip(cand, rings, strict=True):
        D = index.diameter_m[i] / 1e3
        R = index.diameter_m[i] / 2
        ext = EJECTA_EXTENT * R / R_MOON  # rad
        dlat = np.degrees(ext)
        r_sel = np.flatnonzero(np.abs(lat - lat_c[i]) <= dlat)
        if not len(r_sel):
            continue
        coslat = max(np.cos(np.radians(min(89.9, abs(lat_c[i]) + dlat))), 1e-3)
        dlon = min(180.0, np.degrees(ext) / coslat)
        c_sel = np.flatnonzero(np.abs((lon - lon_c[i] + 180.0) % 360.0 - 180.0) <= dlon)
        if not len(c_sel):
            continue
        rs, cs = slice(r_sel[0], r_sel[-1] + 1), slice(c_sel[0], c_sel[-1] + 1)
        chord = np.linalg.norm(unit[rs, cs] - index.unit[i], axis=-1)
        x = chord * R_MOON / R
        near = x < EJECTA_EXTENT
        if not near.any():
            continue
        k = table["degradation"].iat[i]
        w = erase_weight(x)
        h = profile(x, D, k, spec.transition_km)
        z[rs, cs] = z[rs, cs] + w * (ring - z[rs, cs]) + h
        if k < 0.3 and spec.fresh_ejecta_brightening > 0:  # fresh craters: bright walls and ejecta
            glow = spec.fresh_ejecta_brightening * (1 - k / 0.3) * np.exp(-np.clip(x - 0.7, 0, None) / 0.6)
            albedo[rs, cs] *= 1.0 + glow * (x < EJECTA_EXTENT)

    # Small-scale roughness: the >= 2 km octaves on a half-resolution grid, the finest at full resolution.
    rough = _coarse(lambda la, lo, u: fractal(u, R_MOON / 1e3, 4.0, 2.0, spec.hurst, spec.seed + 101), lat, lon, 2)
    fine = spec.roughness_shortest_km
    if fine < 2.0:
        rough += (1.0 / 4.0) ** spec.hurst * fractal(unit, R_MOON / 1e3, 1.0, fine, spec.hurst, spec.seed + 103)
    z += spec.roughness_amplitude_m * (0.25 + 0.75 * highland) * rough  # maria are smoother
    albedo *= 1.0 + 0.06 * _coarse(
        lambda la, lo, u: fractal(u, R_MOON / 1e3, 8.0, 1.6, 0.5, spec.seed + 202), lat, lon, 2
    )

    # Shading in the equirectangular grid, exact for a sun due east or west: rays run along rows.
    dx = px_m * np.cos(np.radians(lat))[:, None]
    dz_de = np.gradient(z, axis=1) / np.maximum(dx, 1.0)
    dz_dn = -np.gradient(z, axis=0) / px_m
    sun = sun_vector(spec.sun_azimuth_deg, spec.sun_elevation_deg)
    radiance = lunar_lambert(dz_de, dz_dn, sun, albedo, spec.lunar_lambert_L)
    east = 1.0 if np.sin(np.radians(spec.sun_azimuth_deg)) >= 0 else -1.0
    # Step one equatorial pixel of ground per march step: more columns per step towards the poles.
    cols_per_step = np.minimum(px_m / np.maximum(dx, 1.0), halo_c / 8.0)
    n_steps = int(np.ceil(shadow_m / px_m)) + 1
    shadow = cast_shadows(z, (east * cols_per_step, 0.0), cols_per_step * dx, spec.sun_elevation_deg, n_steps)
    # Cast or self shadow: a little light scattered from lit terrain. DN 0 stays free for nodata.
    radiance = np.where(shadow | (radiance <= 0), 0.03 * albedo, radiance)
    shaded = np.clip(np.rint(radiance * SHADED_GAIN), 1, 255).astype(np.uint8)

    crop = (slice(halo_r, halo_r + tp), slice(halo_c, halo_c + tp))
    transform = from_origin(-180.0 + tc * spec.tile_deg, lat_top, 1.0 / ppd, 1.0 / ppd)
    for layer, data in (
        ("dem", z[crop].astype(np.float32)),
        ("albedo", albedo[crop].astype(np.float32)),
        ("shaded", shaded[crop]),
    ):
        _write_tile(spec.tile_path(layer, tr, tc), data, transform)
    return peak_rss_mb()


def _ring_references(spec: TileSpec, centers: np.ndarray, radii_m: np.ndarray) -> np.ndarray:
    """The pre-impact surface level of each crater: the base terrain averaged on a ring at 1.2 R. From
    the base terrain only, so every tile a crater touches agrees on it."""
    from trn.geo.frames import small_circle, unit_to_latlon

    if not len(centers):
        return np.zeros(0)
    pts = small_circle(centers, 1.2 * radii_m / R_MOON, 8)  # (n, 8, 3)
    lat, lon = unit_to_latlon(pts)
    return base_height(spec, np.degrees(lat), np.degrees(lon), pts).mean(axis=1)


def _write_tile(path: Path, data: np.ndarray, transform) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    profile = dict(
        driver="GTiff",
        width=data.shape[1],
        height=data.shape[0],
        count=1,
        dtype=data.dtype.name,
        crs=MOON_GEOGRAPHIC,
        transform=transform,
        tiled=True,
        blockxsize=256,
        blockysize=256,
        compress="deflate",
        predictor=3 if data.dtype.kind == "f" else 2,
    )
    with atomic_write(path) as tmp, rasterio.open(tmp, "w", **profile) as ds:
        ds.write(data, 1)
        ds.update_tags(TRN_TILE_CODE=tile_code_digest())


@lru_cache(maxsize=1)  # the code does not change within a process; tiles are written three layers at a time
def tile_code_digest() -> str:
    """Hash of the code a tile's values come from (the tile builder, crater profiles, noise, shading, and the
    map sampling it reads its inputs with).
    Written into each tile: a tile cached by other code keeps the world's key but may differ from a fresh
    build (a changed interpolation moved values at float rounding once, and a fresh clone's Monte Carlo with
    them), so `World.build` says so."""
    import hashlib

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256()
    files = [root / "world" / f"{m}.py" for m in ("tiles", "morphology", "noise", "shading")]
    for f in [*files, root / "data" / "maps.py"]:
        h.update(f.read_bytes())
    return h.hexdigest()[:16]


def tile_code(path: Path) -> str | None:
    """The code digest a tile was built with (None: a tile from before the tag)."""
    with rasterio.open(path) as ds:
        return ds.tags().get("TRN_TILE_CODE")

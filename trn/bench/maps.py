"""Patch rendering from a large GeoTIFF: trn's windowed sampler vs `rasterio.warp.reproject` of the same
patch (GDAL's warper into the orthographic CRS), each in a fresh process so peak memory is its own.
Also the catalog: a field-of-view query vs brute force, and the Robbins CSV vs its parquet cache."""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import time
from pathlib import Path

import numpy as np

from trn import REPO_ROOT
from trn.atomic import atomic_write

WIDTH, HEIGHT = 21_600, 10_800  # 60 px/deg: "large" (>= 20,000 px wide), 233 MB of uint8
N_PATCHES = 60


def bench_dir() -> Path:
    d = REPO_ROOT / "outputs" / "cache" / "bench"
    d.mkdir(parents=True, exist_ok=True)
    return d


def large_geotiff() -> Path:
    """A WAC-like global mosaic (uint8, IAU_2015:30100, tiled, deflate); made once, then reused."""
    import rasterio
    from rasterio.transform import from_origin
    from rasterio.windows import Window

    path = bench_dir() / f"mosaic_{WIDTH}x{HEIGHT}.tif"
    if path.is_file():
        return path
    rng = np.random.default_rng(0)
    tile = (rng.random((512, 512)) * 60 + 90).astype(np.uint8)
    profile = dict(driver="GTiff", width=WIDTH, height=HEIGHT, count=1, dtype="uint8", crs="IAU_2015:30100",
                   transform=from_origin(-180, 90, 360 / WIDTH, 180 / HEIGHT), tiled=True, blockxsize=512,
                   blockysize=512, compress="deflate", BIGTIFF="IF_SAFER")  # fmt: skip
    with atomic_write(path) as tmp, rasterio.open(tmp, "w", **profile) as ds:
        for row in range(0, HEIGHT, 512):
            h = min(512, HEIGHT - row)
            strip = np.tile(tile[:h], (1, WIDTH // 512 + 1))[:, :WIDTH]
            strip = strip + (np.arange(WIDTH) // 97 % 7).astype(np.uint8)[None] * 8  # something to resample
            ds.write(strip, 1, window=Window(0, row, WIDTH, h))
    return path


def places(n: int) -> list[tuple[float, float]]:
    rng = np.random.default_rng(1)
    lat = np.degrees(np.arcsin(rng.uniform(np.sin(np.radians(-85)), np.sin(np.radians(85)), n)))
    return list(zip(lat, rng.uniform(-180, 180, n), strict=True))


def _status_mb(field: str) -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return float(line.split()[1]) / 1024.0
    return float("nan")


def _reset_peak() -> float:
    """Reset this process's peak-RSS mark (Linux clear_refs 5); returns the current RSS in MB.

    ru_maxrss would not do: Linux carries it across fork/exec, so a child reports its parent's peak."""
    with contextlib.suppress(OSError):
        Path("/proc/self/clear_refs").write_text("5")
    return _status_mb("VmRSS")


def _rss_mb() -> float:
    return _status_mb("VmHWM")


def _timed(render, pts, base_mb: float) -> dict:
    """Warm up, then time `render(lat_deg, lon_deg)` over the places; memory relative to base_mb."""
    render(0.0, 0.0)
    start = time.perf_counter()
    patches = [render(la, lo) for la, lo in pts]
    seconds = time.perf_counter() - start
    return {"seconds": seconds, "peak_mb": _rss_mb(), "extra_mb": _rss_mb() - base_mb, "patches": np.stack(patches)}


def _run_trn(path: str, pts) -> dict:
    from trn.data.maps import GeoTiffMap
    from trn.geo.cameras import OrthoCamera, nadir_pose
    from trn.geo.frames import latlonalt_to_xyz

    camera = OrthoCamera()
    base = _reset_peak()  # the process with its libraries, before the map is opened
    with GeoTiffMap(path) as m:
        return _timed(
            lambda la, lo: m.render(camera, nadir_pose(latlonalt_to_xyz(np.radians(la), np.radians(lo), 1e5))),
            pts,
            base,
        )


def _run_reproject(path: str, pts) -> dict:
    import rasterio
    from rasterio.transform import from_origin
    from rasterio.warp import Resampling, reproject

    gsd = 100e3 / 256
    dst_transform = from_origin(-50e3, 50e3, gsd, gsd)
    base = _reset_peak()
    with rasterio.open(path) as src:

        def one(lat, lon):
            out = np.zeros((256, 256), np.float32)
            crs = f"+proj=ortho +lat_0={lat} +lon_0={lon} +R=1737400 +units=m +no_defs"
            reproject(rasterio.band(src, 1), out, dst_transform=dst_transform, dst_crs=crs,
                      resampling=Resampling.bilinear)  # fmt: skip
            return out

        return _timed(one, pts, base)


def _in_fresh_process(fn, *args) -> dict:
    with mp.get_context("spawn").Pool(1) as pool:
        return pool.apply(fn, args)


def _catalog_numbers() -> dict:
    import pandas as pd

    from trn.data.catalog import CraterIndex, read_robbins
    from trn.data.catalog.loaders import ROBBINS_COLUMNS
    from trn.geo.cameras import OrthoCamera, nadir_pose
    from trn.geo.frames import angular_distance, latlonalt_to_xyz

    n = 1_300_000
    csv = bench_dir() / "robbins_like_1300k.csv"
    rng = np.random.default_rng(2)
    if not csv.is_file():
        df = pd.DataFrame({c: np.round(rng.uniform(0.1, 5, n), 4) for c in ROBBINS_COLUMNS})
        df["CRATER_ID"] = [f"{i % 100:02d}-1-{i:06d}" for i in range(n)]
        df["LAT_CIRC_IMG"] = np.round(np.degrees(np.arcsin(rng.uniform(-1, 1, n))), 5)
        df["LON_CIRC_IMG"] = np.round(rng.uniform(0, 360, n), 5)
        df["DIAM_CIRC_IMG"] = np.round(1 + rng.pareto(1.8, n), 4)
        with atomic_write(csv) as tmp:
            df.to_csv(tmp, index=False)
    cache = bench_dir() / "robbins_cache"
    for old in cache.glob("catalogs/*.parquet"):
        old.unlink()
    start = time.perf_counter()
    cat = read_robbins(csv, cache_dir=cache)
    t_csv = time.perf_counter() - start
    start = time.perf_counter()
    cat = read_robbins(csv, cache_dir=cache)
    t_parquet = time.perf_counter() - start

    index, camera = CraterIndex(cat), OrthoCamera()
    poses = [nadir_pose(latlonalt_to_xyz(np.radians(la), np.radians(lo), 1e5)) for la, lo in places(200)]
    cones = [camera.footprint_radius(p) for p in poses]
    start = time.perf_counter()
    for c, a in cones:
        index.query_cone(c, a)
    t_query = (time.perf_counter() - start) / len(cones)
    start = time.perf_counter()
    for c, a in cones[:20]:
        np.flatnonzero(angular_distance(index.unit, c) <= a)
    t_brute = (time.perf_counter() - start) / 20
    start = time.perf_counter()
    for p in poses:
        index.in_view(camera, p)
    t_view = (time.perf_counter() - start) / len(poses)
    return {"csv_s": t_csv, "parquet_s": t_parquet, "query_ms": t_query * 1e3, "brute_ms": t_brute * 1e3,
            "in_view_ms": t_view * 1e3, "rows": len(cat)}  # fmt: skip


def run() -> dict[str, float]:
    path = large_geotiff()
    pts = places(N_PATCHES)
    rounds = [(_in_fresh_process(_run_trn, str(path), pts), _in_fresh_process(_run_reproject, str(path), pts))
              for _ in range(3)]  # alternate, so drift in machine load hits both alike  # fmt: skip
    ours = min((r[0] for r in rounds), key=lambda r: r["seconds"])  # best of 3: the least disturbed run
    gdal = min((r[1] for r in rounds), key=lambda r: r["seconds"])
    inner = (slice(None), slice(2, -2), slice(2, -2))
    diff = np.abs(ours["patches"][inner] - gdal["patches"][inner]).mean()
    rate_ours, rate_gdal = N_PATCHES / ours["seconds"], N_PATCHES / gdal["seconds"]
    size_mb = path.stat().st_size / 2**20
    lines = [
        f"maps: {N_PATCHES} ortho 256x256 patches from a {WIDTH}x{HEIGHT} uint8 GeoTIFF ({size_mb:.0f} MB on "
        f"disk, {WIDTH * HEIGHT / 2**20:.0f} MB decoded); best of 3 fresh processes each",
    ]
    for label, r, rate in (
        ("trn GeoTiffMap.render", ours, rate_ours),
        ("rasterio.warp.reproject", gdal, rate_gdal),
    ):
        lines.append(
            f"  {label:<25} {rate:7.1f} patches/s  peak RSS {r['peak_mb']:6.0f} MB "
            f"(+{r['extra_mb']:.0f} MB over the process before opening the map)"
        )
    lines.append(f"  ratio {rate_ours / rate_gdal:.2f}x; mean |difference| between the two patches {diff:.2f} DN")
    cat = _catalog_numbers()
    lines += [
        f"catalog: Robbins-format CSV, {cat['rows']:,} rows",
        f"  first load (CSV parse + validate + parquet write) {cat['csv_s']:.2f} s; cached load "
        f"{cat['parquet_s']:.2f} s ({cat['csv_s'] / cat['parquet_s']:.0f}x)",
        f"  field-of-view cone query {cat['query_ms'] * 1e3:.1f} us vs brute force {cat['brute_ms']:.1f} ms "
        f"({cat['brute_ms'] / cat['query_ms']:.0f}x); in_view {cat['in_view_ms'] * 1e3:.0f} us",
    ]
    print("\n".join(lines))
    return {"patches_per_s": rate_ours, "reproject_patches_per_s": rate_gdal, "peak_mb": ours["peak_mb"],
            "reproject_peak_mb": gdal["peak_mb"], **cat}  # fmt: skip

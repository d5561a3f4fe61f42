"""The synthetic Moon as a world trn can use like the real one: a global equirectangular GeoTIFF mosaic
(a VRT over tiled, compressed GeoTIFF tiles; layers `shaded` uint8 WAC-like, `dem` float32 m, `albedo`)
and a crater catalog in the Robbins 2018 columns. Tiles are built on first use -- only those a camera
looks at -- or all at once by `make world`, in parallel, and cached by a hash of the world's config."""

from __future__ import annotations

import json
import logging
import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd
import rasterio
from rasterio.transform import from_origin
from scipy.ndimage import gaussian_filter
from tqdm import tqdm

from trn import REPO_ROOT
from trn.atomic import atomic_write
from trn.data.cache import config_hash
from trn.data.maps import GeoTiffMap, MapError
from trn.geo.constants import MOON_GEOGRAPHIC, R_MOON
from trn.world.catalog import (
    checked_shape,
    reference_offsets,
    rim_erased_fraction,
    world_craters,
    write_robbins_csv,
)
from trn.world.tiles import LAYERS, TileSpec, _highlandness, build_tile, tile_code, tile_code_digest

log = logging.getLogger(__name__)


class World:
    def __init__(
        self,
        name: str = "synthetic",
        seed: int = 0,
        pixels_per_degree: int = 78,
        tile_deg: int = 10,
        inputs: dict | None = None,
        small_craters: dict | None = None,
        morphology: dict | None = None,
        roughness: dict | None = None,
        sun: dict | None = None,
        photometry: dict | None = None,
        listing: dict | None = None,
        cache_dir: str | Path | None = None,
        n_jobs: int = -1,
    ):
        if 180 % tile_deg or 360 % tile_deg:
            raise ValueError(f"world.tile_deg={tile_deg} must divide 180")
        data = REPO_ROOT / "data"
        self.inputs = {
            "dem": str(data / "dem/lola_moon_dem_1024x512.tif"),
            "dem_scale": 0.5,
            "albedo": str(data / "albedo/moon-lroc-4k.jpg"),
            "lroc": str(data / "catalogs/LROCCraters.csv"),
            "head": str(data / "catalogs/HeadCraters.csv"),
            **(inputs or {}),
        }
        # `shape` (production | equilibrium: trn.world.catalog.draw_craters) joins the key only when given, so
        # the worlds built before it keep theirs.
        self.small = {"min_diameter_km": 2.0, "n1_highland": 0.035, "n1_mare": 0.008, **(small_craters or {})}
        checked_shape(self.small.get("shape", "production"))  # refused here, not after minutes of building
        self.morphology = {"transition_km": 15.0, "max_draw_diameter_km": 300.0, **(morphology or {})}
        self.roughness = {
            "relief_amplitude_m": 400.0,
            "amplitude_m": 120.0,
            "hurst": 0.8,
            "shortest_km": 0.8,
            **(roughness or {}),
        }
        self.sun = {"azimuth_deg": 90.0, "elevation_deg": 20.0, **(sun or {})}
        if abs(np.sin(np.radians(self.sun["azimuth_deg"]))) < 0.999:
            raise ValueError(
                "world.sun.azimuth_deg must be 90 (east) or 270 (west) for the mosaic; "
                "sweep other directions with map=world_dem_sun"
            )
        self.photometry = {"lunar_lambert_L": 0.7, "fresh_ejecta_brightening": 0.35, **(photometry or {})}
        # Which drawn craters the catalog lists: max_rim_erased (0-1), those with at most that share of their rim
        # inside younger drawn craters (trn.world.catalog.rim_erased_fraction); null: every drawn crater.
        self.listing = {"max_rim_erased": None, **(listing or {})}
        cut = self.listing["max_rim_erased"]
        if cut is not None and not 0.0 <= float(cut) <= 1.0:
            raise ValueError(f"world.listing.max_rim_erased={cut}: expected a fraction in [0, 1] or null")
        self.name, self.seed, self.ppd, self.tile_deg = name, int(seed), int(pixels_per_degree), int(tile_deg)
        self.n_jobs = (os.cpu_count() or 1) if n_jobs in (-1, None) else int(n_jobs)
        # Inputs enter the key by name and size, not path, so clones elsewhere share the same key.
        inputs_key = {
            k: (Path(v).name, Path(v).stat().st_size) if isinstance(v, str) and Path(v).is_file() else v
            for k, v in self.inputs.items()
        }
        key = {
            "seed": self.seed,
            "ppd": self.ppd,
            "tile_deg": self.tile_deg,
            "inputs": inputs_key,
            "small": self.small,
            "morphology": self.morphology,
            "roughness": self.roughness,
            "sun": self.sun,
            "photometry": self.photometry,
            "v": 2,
        }
        # The listing is not in the key: it decides the catalog file alone (`catalog_csv`), so every listing of
        # one world shares its tiles, drawn craters and the detections made on them.
        root = Path(cache_dir) if cache_dir else REPO_ROOT / "outputs" / "cache" / "worlds"
        self.folder = root / f"{name}-{config_hash(key)}"
        self.spec: TileSpec | None = None
        self._code_checked = False  # cached tiles compared with this checkout's tile code (once)

    # -- inputs and catalog (cheap, global) ----------------------------------------------------------
    def prepare(self) -> TileSpec:
        if self.spec is not None:
            return self.spec
        for key in ("dem", "albedo", "lroc", "head"):
            if not Path(self.inputs[key]).is_file():
                raise FileNotFoundError(f"world.inputs.{key}: no such file {self.inputs[key]}")
        prep = self.folder / "inputs"
        prep.mkdir(parents=True, exist_ok=True)
        dem, albedo = prep / "base_dem.tif", prep / "albedo.tif"
        if not dem.is_file():
            with rasterio.open(self.inputs["dem"]) as ds:
                z = ds.read(1).astype(np.float64)
                nodata = ds.nodata
            if nodata is not None and (z == nodata).any():
                z[z == nodata] = np.nan
                z = np.where(np.isnan(z), np.nanmean(z), z)
            z = gaussian_filter(z * float(self.inputs["dem_scale"]), sigma=1.5, mode=["nearest", "wrap"])
            _write_global(dem, z.astype(np.float32))
        if not albedo.is_file():
            grey = cv2.imread(self.inputs["albedo"], cv2.IMREAD_GRAYSCALE)
            if grey is None:
                raise MapError(f"{self.inputs['albedo']}: not a readable image")
            a = gaussian_filter(grey.astype(np.float64), sigma=2.0, mode=["nearest", "wrap"])
            _write_global(albedo, np.clip(a / np.median(a), 0.3, 2.0).astype(np.float32))
        craters = self.folder / "craters.parquet"
        if not craters.is_file():
            with GeoTiffMap(albedo) as amap:
                table = world_craters(
                    self.inputs["lroc"],
                    self.inputs["head"],
                    lambda lat, lon: _highlandness(amap.sample(lat, lon)),
                    self.seed,
                    min_diameter_km=self.small["min_diameter_km"],
                    n1_highland=self.small["n1_highland"],
                    n1_mare=self.small["n1_mare"],
                    shape=self.small.get("shape", "production"),
                )
            table["ref_offset_m"] = reference_offsets(
                table, self.morphology["transition_km"], self.morphology["max_draw_diameter_km"]
            )
            with atomic_write(craters) as tmp:
                table.to_parquet(tmp, index=False)
        catalog = self._catalog_path()
        if not catalog.is_file():  # the listed craters among the drawn ones
            table = pd.read_parquet(craters)
            write_robbins_csv(table[self.listed(table)], catalog)
        self.spec = TileSpec(
            folder=str(self.folder),
            seed=self.seed,
            ppd=self.ppd,
            tile_deg=self.tile_deg,
            base_dem=str(dem),
            base_albedo=str(albedo),
            craters=str(craters),
            transition_km=self.morphology["transition_km"],
            max_draw_diameter_km=self.morphology["max_draw_diameter_km"],
            relief_amplitude_m=self.roughness["relief_amplitude_m"],
            roughness_amplitude_m=self.roughness["amplitude_m"],
            hurst=self.roughness["hurst"],
            roughness_shortest_km=self.roughness["shortest_km"],
            sun_azimuth_deg=self.sun["azimuth_deg"],
            sun_elevation_deg=self.sun["elevation_deg"],
            lunar_lambert_L=self.photometry["lunar_lambert_L"],
            fresh_ejecta_brightening=self.photometry["fresh_ejecta_brightening"],
        )
        return self.spec

    def listed(self, table: pd.DataFrame) -> np.ndarray:
        """Which of the drawn craters (craters.parquet) the catalog lists (world.listing)."""
        cut = self.listing["max_rim_erased"]
        if cut is None:
            return np.ones(len(table), bool)
        # A catalog lists the craters a mapper can trace today: not those whose rim younger craters erased.
        erased = rim_erased_fraction(table, max_draw_km=self.morphology["max_draw_diameter_km"])
        listed = erased <= float(cut)
        log.info("world %s: %d of %d drawn craters listed (rim erased <= %g)", self.name, int(listed.sum()), len(table),
                 cut)  # fmt: skip
        return listed

    def _catalog_path(self) -> Path:
        cut = self.listing["max_rim_erased"]
        suffix = "" if cut is None else f"-rim_erased_le_{float(cut):g}"
        return self.folder / f"catalog_robbins2018{suffix}.csv"

    @property
    def catalog_csv(self) -> Path:
        """The catalog of the listed craters (Robbins 2018 columns): one file per listing rule."""
        self.prepare()
        return self._catalog_path()

    def craters(self) -> pd.DataFrame:
        return pd.read_parquet(self.prepare().craters)

    # -- tiles ---------------------------------------------------------------------------------------
    def all_tiles(self) -> list[tuple[int, int]]:
        nr, nc = self.prepare().n_tiles
        return [(r, c) for r in range(nr) for c in range(nc)]

    def built(self, tr: int, tc: int) -> bool:
        return all(self.prepare().tile_path(layer, tr, tc).is_file() for layer in LAYERS)

    def tiles_for_window(self, row0: int, row1: int, col0: int, col1: int) -> list[tuple[int, int]]:
        tp = self.prepare().tile_px
        nr, nc = self.spec.n_tiles
        rows = range(max(row0, 0) // tp, min(row1, self.spec.height - 1) // tp + 1)
        cols = sorted({(c // tp) % nc for c in range(col0, col1 + 1, max(1, tp // 2))} | {(col1 // tp) % nc})
        return [(r, c) for r in rows if r < nr for c in cols]

    def build(self, tiles: list[tuple[int, int]] | None = None, n_jobs: int | None = None) -> dict[str, float]:
        """Build the missing tiles among `tiles` (all by default), in parallel, then refresh the VRTs."""
        spec = self.prepare()
        wanted = tiles if tiles is not None else self.all_tiles()
        todo = [t for t in wanted if not self.built(*t)]
        missing = set(todo)
        self._check_tile_code([t for t in wanted if t not in missing])
        start = time.perf_counter()
        n_jobs = max(1, min(n_jobs or self.n_jobs, len(todo)))
        peaks = [0.0]
        if todo:
            desc = f"world {self.name} tiles"
            if n_jobs == 1:
                for t in tqdm(todo, desc=desc, unit="tile", disable=len(todo) < 3, mininterval=5):
                    peaks.append(build_tile(spec, *t))
            else:
                # spawn, not fork: a forked worker would share the parent's open GDAL file handles.
                with ProcessPoolExecutor(n_jobs, mp_context=multiprocessing.get_context("spawn")) as pool:
                    futures = [pool.submit(build_tile, spec, *t) for t in todo]
                    for f in tqdm(as_completed(futures), total=len(futures), desc=desc, unit="tile", mininterval=5):
                        peaks.append(f.result())
            self.write_vrts()
        return {
            "tiles_built": float(len(todo)),
            "seconds": time.perf_counter() - start,
            "workers": float(n_jobs if todo else 0),
            "worker_peak_mb": float(max(peaks)),
        }

    def _check_tile_code(self, tiles: list[tuple[int, int]]) -> None:
        """Warn (once per world) when cached tiles were built by other tile code than this checkout's."""
        if not tiles or self._code_checked:
            return
        self._code_checked = True
        current = tile_code_digest()
        other = [t for t in tiles if tile_code(self.spec.tile_path("shaded", *t)) != current]
        if other:
            log.warning("world %s: %d of the %d cached tiles asked for were built by other tile code than this "
                        "checkout's (trn.world.tiles.tile_code_digest); their values may differ from a fresh build. "
                        "Delete %s to rebuild them.", self.name, len(other), len(tiles),
                        self.folder / "tiles")  # fmt: skip

    def write_vrts(self) -> None:
        spec = self.prepare()
        for layer, dtype in LAYERS.items():
            _write_vrt(
                self.folder / f"{layer}.vrt",
                spec,
                layer,
                dtype,
                [t for t in self.all_tiles() if spec.tile_path(layer, *t).is_file()],
            )

    def layer_path(self, layer: str) -> Path:
        path = self.folder / f"{layer}.vrt"
        if not path.is_file():
            self.write_vrts()
        return path

    def describe(self) -> dict[str, Any]:
        spec = self.prepare()
        return {
            "folder": str(self.folder),
            "width": spec.width,
            "height": spec.height,
            "equator_m_per_px": np.pi * R_MOON / 180 / spec.ppd,
            "tiles": len(self.all_tiles()),
            "tiles_built": sum(self.built(*t) for t in self.all_tiles()),
        }


class WorldMap(GeoTiffMap):
    """A layer of a world that builds, before any read, the tiles the read needs."""

    def __init__(self, world: World, layer: str = "shaded"):
        if layer not in LAYERS:
            raise ValueError(f"world layer must be one of {list(LAYERS)}, not {layer!r}")
        self.world, self.layer = world, layer
        super().__init__(world.layer_path(layer))
        self._opened = self._mosaic_version()

    def prefetch(self, camera, poses) -> dict[str, float]:
        """Build, in one parallel batch, every tile these camera poses will read (a dataset's frames)."""
        spec = self.world.prepare()
        v, u = np.mgrid[0 : camera.height : 8j, 0 : camera.width : 8j]
        grid = np.stack([u.ravel(), v.ravel()], axis=-1)
        tiles = set()
        for pose in poses:
            pts, ok = camera.rays_to_surface(pose, grid)
            lat = np.degrees(np.arcsin(np.clip(pts[ok, 2] / np.linalg.norm(pts[ok], axis=1), -1, 1)))
            lon = np.degrees(np.arctan2(pts[ok, 1], pts[ok, 0]))
            rows = np.clip(((90.0 - lat) // spec.tile_deg).astype(int), 0, spec.n_tiles[0] - 1)
            cols = (((lon + 180.0) // spec.tile_deg).astype(int)) % spec.n_tiles[1]
            tiles.update(zip(rows.tolist(), cols.tolist(), strict=True))
        report = self.world.build(sorted(tiles))
        if report["tiles_built"] or self._mosaic_version() != self._opened:
            self.ds.close()
            self.ds = rasterio.open(self.path)
            self._opened = self._mosaic_version()
        return report

    def _mosaic_version(self) -> int:
        return Path(self.path).stat().st_mtime_ns if Path(self.path).exists() else 0

    def _ensure(self, row0: int, row1: int, col0: int, col1: int) -> None:
        missing = [t for t in self.world.tiles_for_window(row0, row1, col0, col1) if not self.world.built(*t)]
        if missing:
            self.world.build(missing)
        # Reopen when the mosaic changed since it was opened -- built here, or by another map of the same world
        # (a DEM and an albedo map open together: the first read builds both layers' tiles, and the second
        # map's handle would still see them as nodata).
        if missing or self._mosaic_version() != self._opened:
            self.ds.close()
            self.ds = rasterio.open(self.path)
            self._opened = self._mosaic_version()


def _write_global(path: Path, data: np.ndarray) -> None:
    h, w = data.shape
    with (
        atomic_write(path) as tmp,
        rasterio.open(
            tmp,
            "w",
            driver="GTiff",
            width=w,
            height=h,
            count=1,
            dtype=data.dtype.name,
            crs=MOON_GEOGRAPHIC,
            transform=from_origin(-180, 90, 360 / w, 180 / h),
            compress="deflate",
        ) as ds,
    ):
        ds.write(data, 1)


def _write_vrt(path: Path, spec: TileSpec, layer: str, dtype: str, tiles: list[tuple[int, int]]) -> None:
    """A GDAL VRT mosaicking the built tiles of a layer into one global raster (missing tiles = nodata)."""
    gdal_type = {"float32": "Float32", "uint8": "Byte"}[dtype]
    nodata = "nan" if dtype == "float32" else "0"
    wkt = rasterio.crs.CRS.from_string(MOON_GEOGRAPHIC).to_wkt()
    tp = spec.tile_px
    sources = "".join(
        f'<SimpleSource><SourceFilename relativeToVRT="1">tiles/{layer}_{r:02d}_{c:02d}.tif</SourceFilename>'
        f'<SourceBand>1</SourceBand><SrcRect xOff="0" yOff="0" xSize="{tp}" ySize="{tp}"/>'
        f'<DstRect xOff="{c * tp}" yOff="{r * tp}" xSize="{tp}" ySize="{tp}"/></SimpleSource>'
        for r, c in tiles
    )
    res = 1.0 / spec.ppd
    xml = (
        f'<VRTDataset rasterXSize="{spec.width}" rasterYSize="{spec.height}"><SRS>{_xml(wkt)}</SRS>'
        f"<GeoTransform>-180.0, {res!r}, 0.0, 90.0, 0.0, {-res!r}</GeoTransform>"
        f'<VRTRasterBand dataType="{gdal_type}" band="1"><NoDataValue>{nodata}</NoDataValue>{sources}'
        "</VRTRasterBand></VRTDataset>"
    )
    with atomic_write(path) as tmp:
        tmp.write_text(xml)
    (path.parent / "world.json").write_text(json.dumps({"tiles": len(tiles), "ppd": spec.ppd}))


def _xml(text: str) -> str:
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;").replace('"', "&quot;")

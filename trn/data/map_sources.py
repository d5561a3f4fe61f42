"""Map sources shipped with trn (config group `map`), turned into the GeoTIFFs the pipeline reads."""

from __future__ import annotations

from pathlib import Path

import cv2
import rasterio
from rasterio.transform import from_origin

from trn.atomic import atomic_write
from trn.data.maps import GeoTiffMap, MapError
from trn.geo.constants import MOON_GEOGRAPHIC


def lroc_color_map(jpeg: str | Path, cache_dir: str | Path) -> GeoTiffMap:
    """The NASA SVS LROC colour mosaic (4096x2048, -180..180 E, 90..-90 N), as a grey GeoTIFF.

    2.67 km/px, brightness-normalised: large-scale albedo, not crater imagery -- it stands in until
    the synthetic Moon (or the real WAC mosaic via `map=geotiff map.path=...`) is used."""
    jpeg = Path(jpeg)
    out = Path(cache_dir) / "maps" / f"{jpeg.stem}.tif"
    if not out.is_file():
        grey = cv2.imread(str(jpeg), cv2.IMREAD_GRAYSCALE)
        if grey is None:
            raise MapError(f"{jpeg}: not a readable image")
        h, w = grey.shape
        out.parent.mkdir(parents=True, exist_ok=True)
        with atomic_write(out) as tmp, rasterio.open(
            tmp, "w", driver="GTiff", width=w, height=h, count=1, dtype="uint8", crs=MOON_GEOGRAPHIC,
            transform=from_origin(-180.0, 90.0, 360.0 / w, 180.0 / h), tiled=True, compress="deflate",
        ) as ds:  # fmt: skip
            ds.write(grey, 1)
    return GeoTiffMap(out)

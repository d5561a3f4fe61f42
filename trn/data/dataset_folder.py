"""A dataset on disk: ``images/`` (8-bit grey PNG), ``masks/`` (RGB PNG: rim in R, center in G),
``frames.parquet`` (one row per image: pose, time, file names) and ``craters.parquet`` (one row per
labelled crater per image: pixel ellipse, catalog id, diameter)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pandas as pd
from tqdm import tqdm

from trn.data.catalog.index import CraterIndex
from trn.data.labels import crater_labels, target_to_png
from trn.data.maps import GeoTiffMap, normalize_percentile
from trn.geo.cameras import Camera, nadir_pose


def write_dataset(
    folder: Path,
    frames: pd.DataFrame,
    world_map: GeoTiffMap,
    index: CraterIndex,
    camera: Camera,
    labels: dict,
    normalize: dict,
    desc: str = "dataset",
    dem_map: GeoTiffMap | None = None,
) -> dict[str, float]:
    """Render and label every frame into `folder`; returns counts. `dem_map`: terrain heights (m) in the
    map's frame, rendered beside each image for the labels' surviving-relief measure (None: not measured)."""
    if hasattr(world_map, "prefetch"):  # a world built on demand: make its tiles in one parallel batch
        world_map.prefetch(camera, [nadir_pose(np.array([r.x, r.y, r.z])) for r in frames.itertuples(index=False)])
    (folder / "images").mkdir(parents=True, exist_ok=True)
    (folder / "masks").mkdir(parents=True, exist_ok=True)
    tables, names = [], []
    for row in tqdm(frames.itertuples(index=False), total=len(frames), desc=desc, unit="img", mininterval=2):
        pose = nadir_pose(np.array([row.x, row.y, row.z]))
        image = normalize_percentile(world_map.render(camera, pose), **normalize)
        dem = dem_map.render(camera, pose) if dem_map is not None else None
        target, table = crater_labels(index, camera, pose, **labels, dem=dem)
        name = f"{row.frame:06d}.png"
        cv2.imwrite(str(folder / "images" / name), image)
        cv2.imwrite(str(folder / "masks" / name), cv2.cvtColor(target_to_png(target), cv2.COLOR_RGB2BGR))
        table.insert(0, "frame", row.frame)
        if len(table):
            tables.append(table)
        names.append(name)
    frames = frames.assign(image=[f"images/{n}" for n in names], mask=[f"masks/{n}" for n in names])
    craters = pd.concat(tables, ignore_index=True) if tables else table.iloc[:0]
    frames = frames.assign(n_craters=craters.groupby("frame").size().reindex(frames["frame"]).fillna(0).to_numpy())
    frames.to_parquet(folder / "frames.parquet", index=False)
    craters.to_parquet(folder / "craters.parquet", index=False)
    return {"images": float(len(frames)), "craters": float(len(craters))}


def read_dataset(folder: str | Path) -> tuple[pd.DataFrame, pd.DataFrame]:
    folder = Path(folder)
    return pd.read_parquet(folder / "frames.parquet"), pd.read_parquet(folder / "craters.parquet")

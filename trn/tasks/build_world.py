"""``make world`` (``+experiment=build_world``): build the world's tiles (all by default), report the
build, and draw the figure of patches at several latitudes and sun elevations beside their labels."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig

from trn.data.catalog import CraterIndex
from trn.data.dem_sun import DemSunMap
from trn.data.labels import CENTER, RIM, crater_labels
from trn.data.maps import normalize_percentile
from trn.geo.cameras import nadir_pose
from trn.geo.frames import latlonalt_to_xyz
from trn.world import World, WorldMap, world_catalog
from trn.world.tiles import peak_rss_mb

log = logging.getLogger(__name__)


def patches_figure(world: World, camera, places, elevations, labels: dict, catalog=None, flown=None, flown_name=""):
    """Rows: places; columns: the WAC-like mosaic, the map the experiments fly (`flown`, when it is not that
    mosaic: e.g. map=world_sensed's camera view), dem+sun at each elevation, and the labels."""
    shaded = WorldMap(world, "shaded")
    dem, albedo = WorldMap(world, "dem"), WorldMap(world, "albedo")
    index = CraterIndex(catalog if catalog is not None else world_catalog(world))
    ncol = 2 + len(elevations) + (flown is not None)
    fig, axes = plt.subplots(len(places), ncol, figsize=(2.6 * ncol, 2.6 * len(places)), squeeze=False)
    for i, (lat, lon, title) in enumerate(places):
        pose = nadir_pose(latlonalt_to_xyz(np.radians(lat), np.radians(lon), 100e3))
        mosaic = normalize_percentile(shaded.render(camera, pose))
        panels = [(mosaic, f"{title}\nmosaic, sun E 20°")]
        if flown is not None:
            panels.append((normalize_percentile(flown.render(camera, pose)), f"as flown: {flown_name}"))
        for el in elevations:
            sun = DemSunMap(dem, albedo, sun_azimuth_deg=90.0, sun_elevation_deg=el)
            panels.append((normalize_percentile(sun.render(camera, pose)), f"dem+sun, E {el:g}°"))
        target, table = crater_labels(index, camera, pose, **labels)
        overlay = np.stack([mosaic] * 3, -1).astype(float) / 255 * 0.55
        overlay[..., 0] = np.maximum(overlay[..., 0], target[..., RIM] / 255)
        overlay[..., 1] = np.maximum(overlay[..., 1], target[..., CENTER] / 255)
        panels.append((overlay, f"labels: {len(table)} craters"))
        for j, (img, name) in enumerate(panels):
            ax = axes[i, j]
            ax.imshow(img, cmap="gray" if img.ndim == 2 else None, vmin=0, vmax=255 if img.ndim == 2 else None)
            ax.set_title(name, fontsize=7)
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(f"trn synthetic Moon, world={world.name}: 100 km orthographic patches (256 px, 390 m/px)", fontsize=9)
    fig.tight_layout()
    return fig


def _flown_map(cfg: DictConfig):
    """The experiments' map when it renders something other than the world's own mosaic (the default world's is
    map=world_sensed: a sun off the image axes and the sensor model), with a short name; else (None, "")."""
    target = str(cfg.map.get("_target_", ""))
    if target.endswith(("world_map", "WorldMap")) and cfg.map.get("layer", "shaded") == "shaded":
        return None, ""
    sun = cfg.map.get("source", cfg.map)
    name = target.rsplit(".", 1)[-1]
    if "sun_azimuth_deg" in sun:
        name += f", sun {float(sun.sun_azimuth_deg):g}° az {float(sun.sun_elevation_deg):g}° el"
    return instantiate(cfg.map), name


def run(cfg: DictConfig, tracker, tiles: str = "all", figure: str | None = None, places=(), elevations=()) -> dict:
    world: World = instantiate(cfg.world)
    start = time.perf_counter()
    world.prepare()
    prepare_s = time.perf_counter() - start
    report = world.build(None if tiles == "all" else [])
    peak_mb = max(peak_rss_mb(), report["worker_peak_mb"])  # the largest of this process and the workers
    craters = world.craters()
    info = world.describe()
    print(
        f"world {world.name}: {info['width']}x{info['height']} px ({info['equator_m_per_px']:.0f} m/px at the"
        f" equator), {info['tiles_built']}/{info['tiles']} tiles in {world.folder}"
    )
    print(
        f"  built {int(report['tiles_built'])} tiles in {report['seconds']:.0f} s (+{prepare_s:.0f} s inputs and "
        f"catalog); peak memory of one process {peak_mb:.0f} MB (x{int(report['workers'])} workers)"
    )
    counts = craters["source"].value_counts().to_dict()
    print("  craters: " + ", ".join(f"{k} {v:,}" for k, v in counts.items()))
    metrics = {
        "tiles_built": report["tiles_built"],
        "build_seconds": report["seconds"],
        "prepare_seconds": prepare_s,
        "peak_process_mb": peak_mb,
        "craters": float(len(craters)),
        "tiles_total": float(info["tiles"]),
    }
    metrics.update({f"craters_{k}": float(v) for k, v in counts.items()})
    if figure:
        camera = instantiate(cfg.camera)
        flown, flown_name = _flown_map(cfg)
        fig = patches_figure(world, camera, [tuple(p) for p in places], list(elevations), dict(cfg.data.labels),
                             flown=flown, flown_name=flown_name)  # fmt: skip
        out = Path(figure)
        out.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(out, dpi=110)
        tracker.log_figure(fig, out.name)
        plt.close(fig)
        if flown is not None and hasattr(flown, "close"):
            flown.close()
        print(f"  figure: {out}")
    return metrics

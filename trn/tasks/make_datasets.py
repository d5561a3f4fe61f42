"""``+experiment=make_datasets``: render and label the paper's datasets, cached by config hash."""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from hydra.utils import instantiate  # noqa: E402
from omegaconf import DictConfig, OmegaConf  # noqa: E402

from trn.data.cache import cached_folder  # noqa: E402
from trn.data.catalog.index import CraterIndex  # noqa: E402
from trn.data.dataset_folder import read_dataset, write_dataset  # noqa: E402

log = logging.getLogger(__name__)


def dataset_key(cfg: DictConfig, split: str) -> dict:
    """Everything that decides a dataset's content; its hash names the cache folder."""
    pick = lambda node: OmegaConf.to_container(node, resolve=True)  # noqa: E731
    return {
        "split": split,
        "frames": pick(cfg.data.datasets[split]),
        "camera": pick(cfg.camera),
        "map": pick(cfg.map),
        "catalog": pick(cfg.catalog),
        "labels": pick(cfg.data.labels),
        "dem": pick(cfg.data.dem) if isinstance(cfg.data.get("dem"), DictConfig) else cfg.data.get("dem"),
        "normalize": pick(cfg.data.normalize),
    }


def preview(folder: Path, n: int = 4):
    """Images with their rim (red) and center (green) targets, for the MLflow run."""
    import cv2

    frames, _ = read_dataset(folder)
    picks = frames.sort_values("n_craters", ascending=False).head(n)
    fig, axes = plt.subplots(2, len(picks), figsize=(3 * len(picks), 6), squeeze=False)
    for k, row in enumerate(picks.itertuples()):
        img = cv2.imread(str(folder / row.image), cv2.IMREAD_GRAYSCALE)
        mask = cv2.cvtColor(cv2.imread(str(folder / row.mask)), cv2.COLOR_BGR2RGB)
        axes[0, k].imshow(img, cmap="gray")
        axes[0, k].set_title(f"lat {row.lat:.1f} lon {row.lon:.1f}", fontsize=8)
        overlay = np.stack([img] * 3, -1).astype(float) / 255 * 0.6
        overlay[..., 0] = np.maximum(overlay[..., 0], mask[..., 0] / 255)
        overlay[..., 1] = np.maximum(overlay[..., 1], mask[..., 1] / 255)
        axes[1, k].imshow(overlay)
        axes[1, k].set_title(f"{int(row.n_craters)} craters", fontsize=8)
    for ax in axes.ravel():
        ax.axis("off")
    fig.tight_layout()
    return fig


def terrain_heights(cfg: DictConfig, world_map):
    """The DEM the labels measure crater relief on (`data.dem`): `auto` -- the world's own DEM when the map
    is a synthetic world, else none; null -- none (every catalog crater labelled); or a map config, e.g. a
    LOLA DEM GeoTIFF beside the real WAC mosaic."""
    spec = cfg.data.get("dem", "auto")
    if spec is None:
        return None
    if spec == "auto":
        if hasattr(world_map, "dem"):  # shaded from the world's DEM per patch (map=world_dem_sun)
            return world_map.dem
        if getattr(world_map, "world", None) is not None:  # the world's shaded mosaic (map=world_shaded)
            from trn.world import world_map as layer_of

            return layer_of(world_map.world, "dem")
        return None
    if isinstance(spec, str):
        raise ValueError(f"data.dem={spec!r}: expected auto, null or a map config (_target_: ...)")
    return instantiate(spec)


def dataset_folder(cfg: DictConfig, split: str, world_map=None, index=None, camera=None) -> tuple[Path, bool]:
    """The cached folder of a dataset split, built first if absent (the maps and catalog are opened only
    then, unless given). Returns (folder, was_cached)."""
    if split not in cfg.data.datasets:
        raise KeyError(f"dataset split {split!r} is not in data.datasets: {list(cfg.data.datasets)}")

    def build(tmp: Path) -> None:
        m = world_map if world_map is not None else instantiate(cfg.map)
        idx = index if index is not None else CraterIndex(instantiate(cfg.catalog))
        cam = camera if camera is not None else instantiate(cfg.camera)
        frames = instantiate(cfg.data.datasets[split])
        dem = terrain_heights(cfg, m)
        write_dataset(tmp, frames, m, idx, cam, dict(cfg.data.labels), dict(cfg.data.normalize), desc=split,
                      dem_map=dem)  # fmt: skip

    return cached_folder(Path(cfg.paths.cache_dir) / "datasets", split, dataset_key(cfg, split), build)


def run(cfg: DictConfig, tracker, splits: Sequence[str] = ("train", "test", "trajectory", "characterization")) -> dict:
    unknown = [s for s in splits if s not in cfg.data.datasets]
    if unknown:
        raise KeyError(f"task.splits names {unknown}, not in data.datasets: {list(cfg.data.datasets)}")
    camera = instantiate(cfg.camera)
    world_map = instantiate(cfg.map)
    index = CraterIndex(instantiate(cfg.catalog))
    metrics: dict[str, float] = {"catalog_craters": float(len(index))}
    for split in splits:
        start = time.perf_counter()
        folder, cached = dataset_folder(cfg, split, world_map, index, camera)
        frames, craters = read_dataset(folder)
        seconds = time.perf_counter() - start
        log.info("%s: %d images, %d craters in %s (%s, %.1f s)", split, len(frames), len(craters), folder,
                 "cached" if cached else "built", seconds)  # fmt: skip
        print(f"{split:>16}: {len(frames):6d} images {len(craters):8d} craters  {folder}"
              f"  [{'cached' if cached else f'built in {seconds:.0f} s'}]")  # fmt: skip
        tracker.set_tags({f"dataset.{split}": str(folder)})
        metrics[f"{split}_images"] = float(len(frames))
        metrics[f"{split}_craters"] = float(len(craters))
        metrics[f"{split}_craters_per_image"] = float(len(craters) / max(1, len(frames)))
        metrics[f"{split}_cached"] = float(cached)
        if not cached:
            metrics[f"{split}_images_per_s"] = float(len(frames) / max(seconds, 1e-9))
        if len(frames):
            fig = preview(folder)
            tracker.log_figure(fig, f"preview_{split}.png")
            plt.close(fig)
    world_map.close()
    return metrics

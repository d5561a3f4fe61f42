"""``+experiment=make_datasets``: render and label the paper's datasets, cached by config hash."""

from __future__ import annotations

import logging
import time
from collections.abc import Sequence
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from hydra.utils import instantiate
from omegaconf import DictConfig

from trn.data.catalog.index import CraterIndex
from trn.data.dataset_folder import read_dataset
from trn.data.splits import dataset_folder

log = logging.getLogger(__name__)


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

"""``+experiment=eval_detector``: the detector (and the Hough baseline) on the held-out `test` dataset --
terrain never seen in training -- scored for catalog craters >= 10 px, beside the paper's numbers."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from hydra.core.hydra_config import HydraConfig  # noqa: E402
from hydra.utils import instantiate  # noqa: E402
from omegaconf import DictConfig  # noqa: E402

from trn.data.catalog import write_nasa_csv  # noqa: E402
from trn.data.dataset_folder import read_dataset  # noqa: E402
from trn.eval.hough import hough_craters  # noqa: E402
from trn.eval.metrics import score_images  # noqa: E402
from trn.tasks.make_datasets import dataset_folder  # noqa: E402

log = logging.getLogger(__name__)
PAPER = {"radial_mean_px": 0.8163, "radial_std_px": 0.4285}


def overlay(image: np.ndarray, truth: pd.DataFrame, det: pd.DataFrame):
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.imshow(image, cmap="gray")
    for r in truth.itertuples():
        ax.add_patch(plt.Circle((r.x, r.y), r.a, fill=False, color="lime", lw=0.8))
    for r in det.itertuples():
        rad = r.a if np.isfinite(r.a) else 3.0
        ax.add_patch(plt.Circle((r.x, r.y), rad, fill=False, color="red", lw=0.8, ls="--"))
    ax.set_axis_off()
    ax.set_title("catalog (green) vs detections (red)", fontsize=8)
    fig.tight_layout()
    return fig


def run(cfg: DictConfig, tracker, split: str = "test", tau_px: float = 2.0, min_diameter_px: float = 10.0,
        baseline: bool = True) -> dict[str, float]:  # fmt: skip
    folder, _ = dataset_folder(cfg, split)
    frames, truth = read_dataset(folder)
    images = [cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE) for p in frames["image"]]
    detector = instantiate(cfg.detector)
    truths = [truth[truth["frame"] == f] for f in frames["frame"]]
    start = time.perf_counter()
    dets = detector.detect(images, truths if detector.needs_truth else None)
    seconds = time.perf_counter() - start
    by_frame = dict(zip(frames["frame"].astype(int), dets, strict=True))
    ours, bins = score_images(by_frame, truth, tau_px, min_diameter_px)
    ours["images_per_s"] = len(images) / seconds
    name = (
        str(HydraConfig.get().runtime.choices.get("detector", "detector")) if HydraConfig.initialized() else "detector"
    )
    results = {name: ours}
    if baseline and name != "hough":
        start = time.perf_counter()
        hough = {int(f): hough_craters(im) for f, im in zip(frames["frame"], images, strict=True)}
        results["hough"], _ = score_images(hough, truth, tau_px, min_diameter_px)
        results["hough"]["images_per_s"] = len(images) / (time.perf_counter() - start)
    table = pd.DataFrame(results).T
    cols = ["recall", "precision", "f1", "radial_mean_px", "radial_std_px", "dx_mean_px", "dy_mean_px", "images_per_s"]
    print(f"\n{split}: {len(images)} images, {int(ours['truth'])} catalog craters >= {min_diameter_px:g} px, "
          f"match within {tau_px:g} px")  # fmt: skip
    print(table[cols].to_string(float_format=lambda v: f"{v:.4f}"))
    print(f"paper: radial mean {PAPER['radial_mean_px']} px, std {PAPER['radial_std_px']} px; "
          "targets: recall >= 0.90, precision >= 0.90, std <= 0.43 px")  # fmt: skip
    print("\nrecall by diameter (px):\n" + bins.to_string(float_format=lambda v: f"{v:.3f}"))
    k = int(np.argmax(frames["n_craters"].to_numpy()))
    fig = overlay(images[k], truth[truth["frame"] == frames["frame"].iloc[k]], dets[k])
    tracker.log_figure(fig, "overlay.png")
    plt.close(fig)
    out = Path(HydraConfig.get().runtime.output_dir) if HydraConfig.initialized() else Path.cwd()
    named = [d.assign(image=n) for d, n in zip(dets, frames["image"], strict=True)]
    tracker.log_artifact(write_nasa_csv(pd.concat(named, ignore_index=True), out / "detections.csv"))
    metrics = {f"{who}_{k}": v for who, res in results.items() for k, v in res.items()}
    return metrics

"""``+experiment=eval_detector``: the detector (and the Hough baseline) on the held-out `test` dataset --
terrain never seen in training -- scored for catalog craters >= 10 px, beside the paper's numbers."""

from __future__ import annotations

import logging
import time

import cv2
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from omegaconf import DictConfig  # noqa: E402

from trn.data.dataset_folder import read_dataset  # noqa: E402
from trn.detect.model import load_detector  # noqa: E402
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


def run(cfg: DictConfig, tracker, checkpoint: str, split: str = "test", tau_px: float = 2.0,
        min_diameter_px: float = 10.0, rim_threshold: float = 0.5, center_threshold: float = 0.5,
        baseline: bool = True) -> dict[str, float]:  # fmt: skip
    folder, _ = dataset_folder(cfg, split)
    frames, truth = read_dataset(folder)
    images = [cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE) for p in frames["image"]]
    model = load_detector(checkpoint)
    start = time.perf_counter()
    dets = model.detect(images, rim_threshold=rim_threshold, center_threshold=center_threshold)
    cnn_s = time.perf_counter() - start
    by_frame = dict(zip(frames["frame"].astype(int), dets, strict=True))
    cnn, cnn_bins = score_images(by_frame, truth, tau_px, min_diameter_px)
    results = {"cnn": cnn}
    if baseline:
        start = time.perf_counter()
        hough = {int(f): hough_craters(im) for f, im in zip(frames["frame"], images, strict=True)}
        hough_s = time.perf_counter() - start
        results["hough"], _ = score_images(hough, truth, tau_px, min_diameter_px)
        results["hough"]["images_per_s"] = len(images) / hough_s
    cnn["images_per_s"] = len(images) / cnn_s
    table = pd.DataFrame(results).T
    cols = ["recall", "precision", "f1", "radial_mean_px", "radial_std_px", "dx_mean_px", "dy_mean_px", "images_per_s"]
    print(f"\n{split}: {len(images)} images, {int(cnn['truth'])} catalog craters >= {min_diameter_px:g} px, "
          f"match within {tau_px:g} px")  # fmt: skip
    print(table[cols].to_string(float_format=lambda v: f"{v:.4f}"))
    print(f"paper: radial mean {PAPER['radial_mean_px']} px, std {PAPER['radial_std_px']} px; "
          "targets: recall >= 0.90, precision >= 0.90, std <= 0.43 px")  # fmt: skip
    print("\nrecall by diameter (px):\n" + cnn_bins.to_string(float_format=lambda v: f"{v:.3f}"))
    k = int(np.argmax(frames["n_craters"].to_numpy()))
    fig = overlay(images[k], truth[truth["frame"] == frames["frame"].iloc[k]], dets[k])
    tracker.log_figure(fig, "overlay.png")
    plt.close(fig)
    metrics = {f"cnn_{k}": v for k, v in cnn.items()}
    if baseline:
        metrics.update({f"hough_{k}": v for k, v in results["hough"].items()})
    return metrics

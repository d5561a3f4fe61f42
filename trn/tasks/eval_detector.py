"""``+experiment=eval_detector``: the detector (and the Hough baseline) on the held-out `test` dataset --
terrain never seen in training -- beside the paper's numbers. Two scores: the headline one for the craters
an image can show -- >= 10 px, whole rim in the frame (the challenge's "fully observable" rule, which the
paper supervises with) and keeping >= 20 % of a fresh crater's relief (the labels' `min_relief`) -- and,
as `catalog_*`, the same for every catalog crater >= 10 px, seen or not."""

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
        baseline: bool = True, min_relief: float | None = 0.2, in_frame: bool = True) -> dict[str, float]:  # fmt: skip
    folder, _ = dataset_folder(cfg, split)
    frames, truth = read_dataset(folder)
    images = [cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE) for p in frames["image"]]
    detector = instantiate(cfg.detector)
    truths = [truth[truth["frame"] == f] for f in frames["frame"]]
    start = time.perf_counter()
    dets = detector.detect(images, truths if detector.needs_truth else None)
    seconds = time.perf_counter() - start
    by_frame = dict(zip(frames["frame"].astype(int), dets, strict=True))
    size = (images[0].shape[1], images[0].shape[0]) if images else (256, 256)
    rules = {"min_relief": min_relief, "in_frame": in_frame, "size": size}
    if min_relief is not None and "relief" in truth and truth["relief"].isna().all():
        log.warning("%s: no crater relief in the labels (no DEM): every crater >= %g px is scored", folder,
                    min_diameter_px)  # fmt: skip
    ours, bins = score_images(by_frame, truth, tau_px, min_diameter_px, **rules)
    catalog, catalog_bins = score_images(by_frame, truth, tau_px, min_diameter_px)
    ours.update({f"catalog_{k}": v for k, v in catalog.items()})
    ours["images_per_s"] = len(images) / seconds
    name = (
        str(HydraConfig.get().runtime.choices.get("detector", "detector")) if HydraConfig.initialized() else "detector"
    )
    results = {name: ours}
    if baseline and name != "hough":
        start = time.perf_counter()
        hough = {int(f): hough_craters(im) for f, im in zip(frames["frame"], images, strict=True)}
        results["hough"], _ = score_images(hough, truth, tau_px, min_diameter_px, **rules)
        results["hough"].update(
            {f"catalog_{k}": v for k, v in score_images(hough, truth, tau_px, min_diameter_px)[0].items()}
        )
        results["hough"]["images_per_s"] = len(images) / (time.perf_counter() - start)
    table = pd.DataFrame(results).T
    cols = ["recall", "precision", "f1", "radial_mean_px", "radial_std_px", "dx_mean_px", "dy_mean_px", "images_per_s"]
    rule = " and ".join(r for r, on in [("whole rim in the frame", in_frame),
                                         (f"relief >= {min_relief:g} of a fresh crater's", min_relief is not None)]
                        if on) or "all"  # fmt: skip
    fmt = lambda v: f"{v:.4f}"  # noqa: E731
    print(f"\n{split}: {len(images)} images, match within {tau_px:g} px")
    print(f"scored: {int(ours['truth'])} craters >= {min_diameter_px:g} px, {rule}")
    print(table[cols].to_string(float_format=fmt))
    print(f"\nevery catalog crater >= {min_diameter_px:g} px ({int(ours['catalog_truth'])}, seen or not):")
    print(table[[f"catalog_{c}" for c in cols[:5]]].rename(columns=lambda c: c[8:]).to_string(float_format=fmt))
    print(f"paper: radial mean {PAPER['radial_mean_px']} px, std {PAPER['radial_std_px']} px; "
          "targets: recall >= 0.90, precision >= 0.90, std <= 0.43 px")  # fmt: skip
    by_size = pd.concat([bins, catalog_bins], axis=1, keys=["scored", "catalog"])
    print("\nrecall by diameter (px):\n" + by_size.to_string(float_format=lambda v: f"{v:.3f}"))
    k = int(np.argmax(frames["n_craters"].to_numpy()))
    fig = overlay(images[k], truth[truth["frame"] == frames["frame"].iloc[k]], dets[k])
    tracker.log_figure(fig, "overlay.png")
    plt.close(fig)
    out = Path(HydraConfig.get().runtime.output_dir) if HydraConfig.initialized() else Path.cwd()
    named = [d.assign(image=n) for d, n in zip(dets, frames["image"], strict=True)]
    tracker.log_artifact(write_nasa_csv(pd.concat(named, ignore_index=True), out / "detections.csv"))
    metrics = {f"{who}_{k}": v for who, res in results.items() for k, v in res.items()}
    return metrics

"""``python -m trn.run task=detect detect.input=PATH detect.output=OUT``: the detector on your own images
(files, a folder or a glob), at the detector's training scale, to one NASA-challenge CSV."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm import tqdm

from trn.data.catalog import write_nasa_csv
from trn.detect.user_images import ImageReadError, detect_image, list_inputs, overlay_png, read_image

log = logging.getLogger(__name__)


def run(cfg: DictConfig, tracker, input: str | None = None, output: str | None = None, gsd_m: float | None = None,
        model_gsd_m: float = 390.625, tile: int = 256, overlap: int = 48, merge_px: float = 3.0,
        overlays: bool = False) -> dict[str, float]:  # fmt: skip
    if not input:
        raise ValueError("task=detect needs detect.input=PATH (an image, a folder or a glob)")
    out = Path(output) if output else Path.cwd() / "detections"
    out.mkdir(parents=True, exist_ok=True)
    files = list_inputs(input)
    detector = instantiate(cfg.detector)
    if getattr(detector, "needs_truth", False):
        raise ValueError("detector=simulated needs catalog truth; task=detect runs a real detector (cnn or hough)")
    if gsd_m is None:
        log.info("detect.gsd_m not given: GeoTIFFs are rescaled from their own transform, other images run at "
                 "native resolution (the detector was trained at %.1f m/px)", model_gsd_m)  # fmt: skip
    tables, per_image, failed = [], [], []
    start = time.perf_counter()
    for path in tqdm(files, desc="detect", unit="img"):
        try:
            image = read_image(path)
        except ImageReadError as e:
            log.error("skipped: %s", e)
            failed.append(str(path))
            continue
        det, info = detect_image(image, detector, model_gsd_m, gsd_m, tile, overlap, merge_px,
                                 dict(cfg.data.normalize))  # fmt: skip
        if info["gsd_m"] is None:
            log.info("%s: no ground sample distance known; detecting at native resolution", path.name)
        tables.append(det.assign(image=path.name))
        per_image.append({"image": path.name, "craters": len(det), **info})
        if overlays:
            overlay_png(image, det, out / "overlays" / f"{path.stem}.png")
    seconds = time.perf_counter() - start
    cols = ["x", "y", "a", "b", "theta_deg", "score", "image"]
    all_det = pd.concat(tables, ignore_index=True) if tables else pd.DataFrame(columns=cols)
    csv = write_nasa_csv(all_det, out / "detections.csv")
    summary = pd.DataFrame(per_image)
    summary.to_csv(out / "images.csv", index=False)
    tracker.log_artifact(csv)
    tracker.log_artifact(out / "images.csv")
    for k, row in enumerate(per_image):
        tracker.log_metrics({"craters_per_image": float(row["craters"])}, step=k)
    skipped = f"; {len(failed)} skipped (unreadable): {failed}" if failed else ""
    print(f"{len(per_image)} images, {len(all_det)} craters -> {csv}{skipped}")
    return {"images": float(len(per_image)), "craters": float(len(all_det)), "failed": float(len(failed)),
            "images_per_s": len(per_image) / max(seconds, 1e-9)}  # fmt: skip

"""``task=quantize``: the configured CNN detector's int8 network (trn.detect.quantize), calibrated on frames
rendered from `map` at the first `n_calibration` places of the detector's training set, saved beside its
checkpoint -- then both networks run on `n_check` held-out test places, side by side: what int8 keeps of
the float detector's detections, how far their centres move, each one's recall and centre error against the
catalog's projected craters, and how fast each runs on one core.

    python -m trn.run +experiment=quantize          (make quantize; the shipped models/unetpp_cpu, published)
    python -m trn.run task=quantize detector.checkpoint=PATH
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig

from trn.data.catalog import CraterIndex
from trn.data.maps import normalize_percentile
from trn.detect.datasets import to_tensors
from trn.detect.quantize import quantize_int8, save_int8
from trn.geo.cameras import nadir_pose
from trn.workflow.publish import publish as publish_files

log = logging.getLogger(__name__)


def render_places(cfg: DictConfig, places: pd.DataFrame, world_map=None, camera=None) -> list[np.ndarray]:
    """Grey uint8 frames of `map` seen by `camera` from nadir above each place (x, y, z columns)."""
    world_map = world_map if world_map is not None else instantiate(cfg.map)
    camera = camera if camera is not None else instantiate(cfg.camera)
    poses = [nadir_pose(np.array([r.x, r.y, r.z])) for r in places.itertuples(index=False)]
    if hasattr(world_map, "prefetch"):
        world_map.prefetch(camera, poses)
    return [normalize_percentile(world_map.render(camera, p), **dict(cfg.data.normalize)) for p in poses]


def agreement(reference: list[pd.DataFrame], other: list[pd.DataFrame], match_px: float = 2.0) -> dict[str, float]:
    """How `other`'s detections (per frame) keep `reference`'s: the fraction of reference detections with one
    within match_px (nearest centre), the count ratio, and the matched centres' shift (std per axis, px)."""
    n_ref = n_other = n_kept = 0
    shift = []
    for a, b in zip(reference, other, strict=True):
        n_ref, n_other = n_ref + len(a), n_other + len(b)
        kept, moved = _nearest_within(a.x.to_numpy(), a.y.to_numpy(), b, match_px)
        n_kept += kept
        shift += moved
    shift = np.concatenate(shift) if shift else np.zeros(0)
    return {"kept_fraction": n_kept / max(n_ref, 1), "count_ratio": n_other / max(n_ref, 1),
            "centre_shift_std_px": float(shift.std()) if len(shift) else float("nan"),
            "reference_detections": float(n_ref)}  # fmt: skip


def _nearest_within(x: np.ndarray, y: np.ndarray, det: pd.DataFrame, tol_px: float) -> tuple[int, list]:
    """Of the points (x, y), how many have their nearest detection of `det` closer than tol_px (one-to-one
    not enforced), and those points' offsets from it: [x - det.x, y - det.y]."""
    if not len(x) or not len(det):
        return 0, []
    dx, dy = det.x.to_numpy(), det.y.to_numpy()
    d = np.hypot(x[:, None] - dx[None], y[:, None] - dy[None])
    j = d.argmin(axis=1)
    ok = d[np.arange(len(x)), j] < tol_px
    return int(ok.sum()), [x[ok] - dx[j[ok]], y[ok] - dy[j[ok]]]


def truth_scores(found: list[pd.DataFrame], truths: list[dict], min_diameter_px: float = 10.0,
                 tol_px: float = 2.0) -> dict[str, float]:  # fmt: skip
    """Recall of the catalog craters >= min_diameter_px with their whole rim in the frame (the nearest detection
    within tol_px, one-to-one not enforced: the same rule for both networks) and the matched centres' error
    (per axis std, px) against the catalog's projected centres."""
    n_true = n_found = 0
    err = []
    for det, truth in zip(found, truths, strict=True):
        x, y, a = truth["x"], truth["y"], truth["a"]
        keep = (2 * a >= min_diameter_px) & (x - a >= 0) & (y - a >= 0) & (x + a <= 255) & (y + a <= 255)
        n_true += int(keep.sum())
        found_here, off = _nearest_within(x[keep], y[keep], det, tol_px)
        n_found += found_here
        err += [-e for e in off]  # detection minus truth
    err = np.concatenate(err) if err else np.zeros(0)
    return {"recall": n_found / max(n_true, 1), "centre_error_std_px": float(err.std()) if len(err) else float("nan"),
            "catalog_craters": float(n_true)}  # fmt: skip


def run(cfg: DictConfig, tracker, n_calibration: int = 64, n_check: int = 64, output: str | None = None,
        publish_dir: str | None = None, publish: bool | None = None):  # fmt: skip
    detector = instantiate(cfg.detector)
    if not hasattr(detector, "checkpoint") or not hasattr(detector, "thresholds"):
        raise ValueError(f"task=quantize needs a CNN detector (detector={cfg.detector.get('_target_')}); "
                         "e.g. detector=cnn")  # fmt: skip
    model = detector.model  # the float network (int8 or not in the config, quantize the checkpoint's weights)
    model.use_int8(None)
    world_map, camera = instantiate(cfg.map), instantiate(cfg.camera)
    places = instantiate(cfg.data.datasets.train)
    log.info("calibrating on %d training places (rendered from the map)", n_calibration)
    calibration = render_places(cfg, places.iloc[:n_calibration], world_map, camera)
    qnet = quantize_int8(model.net, torch.stack([to_tensors(im)["image"] for im in calibration]))
    path = save_int8(qnet, detector.checkpoint, output)
    log.info("int8 network: %s", path)

    test = instantiate(cfg.data.datasets.test).iloc[:n_check]
    check = render_places(cfg, test, world_map, camera)
    index = CraterIndex(instantiate(cfg.catalog))
    truths = [index.seen_craters(camera, nadir_pose(np.array([r.x, r.y, r.z]))) for r in test.itertuples(index=False)]
    threads = torch.get_num_threads()
    torch.set_num_threads(1)  # as the Monte Carlo's workers run it
    model.frozen_inference = True
    rates, found = {"fp32": 0.0, "int8": 0.0}, {}
    try:
        for kind, net in (("fp32", None), ("int8", qnet)) * 2:  # alternated, the faster of two: less noise
            model.use_int8(net)
            list(model.probabilities(check[: detector.batch_size], detector.batch_size))  # trace + warm-up
            start = time.perf_counter()
            maps = list(model.probabilities(check, detector.batch_size))
            rates[kind] = max(rates[kind], len(check) / (time.perf_counter() - start))
            found[kind] = [model.extract(p, **detector.thresholds) for p in maps]
    finally:
        torch.set_num_threads(threads)
        model.use_int8(None)
    metrics = {f"int8_{k}": v for k, v in agreement(found["fp32"], found["int8"]).items()}
    for kind in ("fp32", "int8"):
        metrics.update({f"{kind}_{k}": v for k, v in truth_scores(found[kind], truths).items()})
    metrics.update({"fp32_network_img_s": rates["fp32"], "int8_network_img_s": rates["int8"],
                    "int8_speedup": rates["int8"] / rates["fp32"]})  # fmt: skip
    log.info("int8 vs fp32 on %d held-out frames: %.3f of detections kept (count ratio %.3f), centre shift std "
             "%.3f px; network %.1f vs %.1f img/s on one core (%.2fx)", n_check, metrics["int8_kept_fraction"],
             metrics["int8_count_ratio"], metrics["int8_centre_shift_std_px"], rates["int8"], rates["fp32"],
             metrics["int8_speedup"])  # fmt: skip
    log.info("against the catalog (craters >= 10 px, whole rim in the frame, nearest within 2 px): recall %.3f "
             "fp32, %.3f int8; centre error std %.3f / %.3f px", metrics["fp32_recall"], metrics["int8_recall"],
             metrics["fp32_centre_error_std_px"], metrics["int8_centre_error_std_px"])  # fmt: skip
    table = pd.DataFrame([{"quantity": k, "value": v} for k, v in metrics.items()])
    publish_files(tracker, publish_dir, {"summary.csv": table}, flag=publish)
    tracker.log_artifact(str(path))
    return metrics

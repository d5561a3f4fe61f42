"""``+experiment=fit_lean``: measure a CNN detector's centre lean by crater size and sun on labelled synthetic places
(the train split's, never the held-out band) and save it as the detector's lean calibration (trn.eval.lean).

The places are rendered under each sun azimuth of `sun_azimuths_deg` (the map's elevation); the detector's
detections are paired one-to-one with the catalog craters within `gate_px` (wider than the score's tau, so that a
correction can bring a pair inside it); the mean (dx, dy) per detected-radius bin and sun is the calibration
(trn.eval.lean.LeanCalibration: interpolated between the measured suns), written to `output`, and checked by
measuring it on half of the images and subtracting it on the other half. The Monte Carlo subtracts the saved lean
from the detections it gives the filter when the detector names the file (`detector.lean`;
trn.sim.setup.lean_correction)."""

from __future__ import annotations

from pathlib import Path

import cv2
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from trn.data.dataset_folder import read_dataset
from trn.data.splits import dataset_folder
from trn.eval.lean import (
    MIN_PAIRS,
    LeanCalibration,
    calibration_cross_check,
    centre_stats,
    detector_identity,
    lean_figure,
    matched_offsets,
)
from trn.sim.setup import detector_key
from trn.workflow import publish as publishing


def lean_pairs(cfg: DictConfig, detector, split: str, sun_azimuth_deg: float, min_diameter_px: float,
               gate_px: float) -> pd.DataFrame:  # fmt: skip
    """The detector's matched pairs (frame, sun_azimuth_deg, r, dx, dy) on the split's places under that sun."""
    at_sun = OmegaConf.merge(cfg, {"map": {"source": {"sun_azimuth_deg": float(sun_azimuth_deg)}}})
    folder, _ = dataset_folder(at_sun, split)
    frames, truth = read_dataset(folder)
    images = [cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE) for p in frames["image"]]
    found = detector.detect(images)
    size = (images[0].shape[1], images[0].shape[0])
    parts = [matched_offsets(d, truth[truth["frame"] == f], size, min_diameter_px, gate_px).assign(frame=int(f))
             for f, d in zip(frames["frame"], found, strict=True)]  # fmt: skip
    return pd.concat(parts, ignore_index=True).assign(sun_azimuth_deg=float(sun_azimuth_deg))


def run(cfg: DictConfig, tracker, output: str, split: str = "train", sun_azimuths_deg: list[float] | None = None,
        min_diameter_px: float = 8.0, gate_px: float = 3.0, tau_px: float = 2.0, min_pairs: int = MIN_PAIRS,
        publish_dir: str | None = None, publish: bool | None = None) -> dict[str, float]:  # fmt: skip
    azimuths = [float(a) for a in (sun_azimuths_deg or [])]
    if len(azimuths) < 3:
        raise ValueError(f"task.sun_azimuths_deg={azimuths}: expected >= 3 azimuths (the lean is interpolated "
                         "between them, all round)")  # fmt: skip
    elevation = OmegaConf.select(cfg, "map.source.sun_elevation_deg")
    if OmegaConf.select(cfg, "map.source.sun_azimuth_deg") is None or elevation is None:
        raise ValueError(f"task=fit_lean: the map ({OmegaConf.select(cfg, 'map._target_')}) has no "
                         "map.source.sun_azimuth_deg / sun_elevation_deg to turn (world_sensed has)")  # fmt: skip
    det_cfg = detector_key(cfg.detector)
    if not isinstance(det_cfg, dict) or "checkpoint" not in det_cfg:
        raise ValueError("task=fit_lean measures a CNN detector's lean: use e.g. detector=cnn_moon")
    detector = instantiate(cfg.detector)
    table = pd.concat([lean_pairs(cfg, detector, split, a, min_diameter_px, gate_px)
                       for a in tqdm(azimuths, desc="suns", unit="sun")], ignore_index=True)  # fmt: skip
    lean = LeanCalibration.from_pairs(table, float(elevation), detector_identity(det_cfg), min_pairs=min_pairs)
    path = lean.save(output)
    checked = calibration_cross_check(table, tau_px=tau_px, min_pairs=min_pairs)
    mean = checked.mean(numeric_only=True)
    print(f"\n{len(table)} pairs (>= {min_diameter_px:g} px, within {gate_px:g} px) under {len(azimuths)} suns at "
          f"{float(elevation):g} deg elevation; written to {path}")  # fmt: skip
    print("fitted on one half of the images, subtracted on the other (the score's tau):")
    print(checked.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    metrics = {"pairs": float(len(table)), "suns": float(len(azimuths)), "sun_elevation_deg": float(elevation)}
    for k in ("radial_mean_px", "radial_std_px", "matches"):
        metrics.update({f"{k}_before": float(mean[f"{k}_before"]), f"{k}_after": float(mean[f"{k}_after"])})
    by_sun = checked.groupby("sun_azimuth_deg").mean(numeric_only=True)
    for a, row in by_sun.iterrows():
        for axis in ("dx", "dy"):
            metrics[f"sun{a:g}_{axis}_mean_px_before"] = float(row[f"{axis}_mean_px_before"])
            metrics[f"sun{a:g}_{axis}_mean_px_after"] = float(row[f"{axis}_mean_px_after"])
    # the largest over every sun and half (not of the halves' mean, in which their opposite errors cancel)
    metrics["abs_bias_px_before"] = float(checked[["dx_mean_px_before", "dy_mean_px_before"]].abs().to_numpy().max())
    metrics["abs_bias_px_after"] = float(checked[["dx_mean_px_after", "dy_mean_px_after"]].abs().to_numpy().max())
    overall = centre_stats(table, tau_px)
    metrics.update({f"all_{k}": float(v) for k, v in overall.items()})
    out = publishing.publish(tracker, publish_dir, {"cross_checked.csv": (checked, {"index": False}),
                                                    "lean.png": lean_figure(table)}, flag=publish)  # fmt: skip
    table.to_parquet(out / "pairs.parquet", index=False)  # every pair, for another model of the lean
    tracker.log_artifact(Path(path))
    return metrics

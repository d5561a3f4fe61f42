"""``+experiment=tune_extraction``: choose the CNN detector's extraction parameters (thresholds, the
rim-only ring rules of ``trn.detect.extract``) on the training set's validation hold-out -- the frames
`task=train_detector` kept out for model selection, never the test set -- by the F1 of the score
`eval_detector` reports. The network runs once; each grid point only re-extracts."""

from __future__ import annotations

import logging

import cv2
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from trn.config import job_dir
from trn.data.dataset_folder import read_dataset
from trn.data.splits import dataset_folder
from trn.detect.datamodule import holdout_split
from trn.eval.extraction_grid import grid_points, sweep

log = logging.getLogger(__name__)
TOP_LEVEL = ("rim_threshold", "center_threshold")  # detector.<key>; the rest are detector.extraction.<key>


def run(cfg: DictConfig, tracker, grid: dict, split: str = "train", val_fraction: float = 0.1, tau_px: float = 2.0,
        min_diameter_px: float = 10.0, min_relief: float | None = 0.2, in_frame: bool = True,
        seed: int = 0) -> dict[str, float]:  # fmt: skip
    grid = OmegaConf.to_container(grid, resolve=True) if isinstance(grid, DictConfig) else dict(grid)
    detector = instantiate(cfg.detector)
    if not hasattr(detector, "model"):
        raise ValueError("task=tune_extraction tunes the CNN's extraction: use detector=cnn")
    unknown = sorted(set(grid) - set(detector.thresholds))
    if unknown:
        raise ValueError(f"task.grid: unknown key(s) {unknown}; expected some of {sorted(detector.thresholds)}")
    folder, _ = dataset_folder(cfg, split)
    frames, truth = read_dataset(folder)
    _, rows = holdout_split(len(frames), val_fraction, seed)
    held = frames.iloc[sorted(rows)]
    images = [cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE) for p in held["image"]]
    ids = held["frame"].astype(int).tolist()
    probs = list(tqdm(detector.model.probabilities(images, detector.batch_size), total=len(images),
                      desc="network", unit="img"))  # fmt: skip
    table = sweep(probs, truth[truth["frame"].isin(ids)], ids, detector.thresholds, grid, tau_px, min_diameter_px,
                  min_relief, in_frame)  # fmt: skip
    print(f"\n{split} hold-out: {len(images)} images (val_fraction {val_fraction:g}, seed {seed}); by F1:")
    print(table.drop(columns="point").to_string(float_format=lambda v: f"{v:.4f}"))
    best = table.iloc[0].to_dict()
    point = grid_points(grid)[int(best["point"])]  # the values as the grid gave them (ints stay ints)
    value = lambda v: "null" if v is None else v  # noqa: E731
    overrides = [f"detector.{k}={value(v)}" if k in TOP_LEVEL else f"detector.extraction.{k}={value(v)}"
                 for k, v in point.items()]  # fmt: skip
    print("best: " + " ".join(overrides))
    out = job_dir()
    table.to_csv(out / "extraction_grid.csv", index=False)
    tracker.log_artifact(out / "extraction_grid.csv")
    return {f"best_{k}": float(best[k]) for k in ("recall", "precision", "f1", "radial_std_px")}

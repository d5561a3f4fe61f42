"""``+experiment=fit_verifier``: fit a CNN detector's candidate verifier (trn.detect.verify) on labelled synthetic
frames -- the train split's places, never the held-out band nor real images. The network runs once over the
frames; its peaks above `candidate_threshold` become candidates, each labelled by its match to the catalog after
the detector's own rim refinement (as the scorer matches), and described by `candidate_features` before it (as
the detector reads them). A share of the frames is held out: the loss and what each min_ratio keeps there are
reported. The verifier is written to `output` and its min_ratio is chosen afterwards, with `eval_detector` on a
selection set (the verifier's model card has the command)."""

from __future__ import annotations

import logging
from pathlib import Path

import cv2
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import torch
from hydra.utils import instantiate
from omegaconf import DictConfig
from tqdm import tqdm

from trn.data.dataset_folder import read_dataset
from trn.data.splits import dataset_folder
from trn.detect.datamodule import holdout_split
from trn.detect.verify import CLASSES, candidate_features, fit_verifier, kept_by_ratio
from trn.eval.metrics import match
from trn.workflow import publish as publishing

log = logging.getLogger(__name__)


def candidate_classes(det: pd.DataFrame, truth: pd.DataFrame, tau_px: float, min_diameter_px: float) -> np.ndarray:
    """Each detection's class index (CLASSES) against one frame's catalog craters (x, y, a): its one-to-one match
    within tau_px (trn.eval.metrics.match, as the scorer's) and that crater's diameter."""
    cls = np.zeros(len(det), np.int64)
    if not len(det) or not len(truth):
        return cls
    i, j = match(det[["x", "y"]].to_numpy(float), truth[["x", "y"]].to_numpy(float), tau_px)
    cls[i] = np.where(2.0 * truth["a"].to_numpy(float)[j] >= min_diameter_px, 2, 1)
    return cls


def labelled_candidates(detector, images: list[np.ndarray], truths: list[pd.DataFrame], candidate_threshold: float,
                        tau_px: float, min_diameter_px: float) -> tuple[np.ndarray, ...]:  # fmt: skip
    """Features, classes and frame index (three arrays) of every candidate peak of `detector` (a centernet
    CnnDetector, run without a verifier) on the images, against each image's catalog craters."""
    extraction = {**detector.thresholds, "center_threshold": candidate_threshold}
    extraction.pop("verify", None)
    feats, classes, frame = [], [], []
    maps = detector.model.probabilities(images, detector.batch_size, detector.tta)
    for k, (m, truth) in enumerate(tqdm(zip(maps, truths, strict=True), total=len(images), desc="candidates",
                                        unit="img")):  # fmt: skip
        seen = []

        def record(det, heat, log_radius, rim, seen=seen):  # keeps every peak; notes what the verifier would read
            seen.append(candidate_features(det, heat, log_radius, rim))
            return np.ones(len(det), bool)

        det = detector.model.extract(m, **extraction, verify=record)
        if not len(det):
            continue
        feats.append(seen[0])
        classes.append(candidate_classes(det, truth, tau_px, min_diameter_px))
        frame.append(np.full(len(det), k))
    if not feats:
        raise ValueError(f"task=fit_verifier: no peak above candidate_threshold={candidate_threshold} in "
                         f"{len(images)} images")  # fmt: skip
    return np.concatenate(feats), np.concatenate(classes), np.concatenate(frame)


def retention(model, features: np.ndarray, classes: np.ndarray, min_ratios: list[float]) -> pd.DataFrame:
    """Per min_ratio, the share of each class's candidates the verifier keeps."""
    p = model.probabilities(features)
    rows = {}
    for ratio in min_ratios:
        kept = kept_by_ratio(p, ratio)
        rows[ratio] = {f"kept_{c}": float(kept[classes == i].mean()) if (classes == i).any() else float("nan")
                       for i, c in enumerate(CLASSES)}  # fmt: skip
    return pd.DataFrame.from_dict(rows, orient="index")


def run(cfg: DictConfig, tracker, output: str, split: str = "train", candidate_threshold: float = 0.12,
        tau_px: float = 2.0, min_diameter_px: float = 10.0, val_fraction: float = 0.2, hidden: int = 32,
        epochs: int = 60, lr: float = 3e-3, weight_decay: float = 1e-4, seed: int = 0,
        min_ratios: list[float] | None = None, publish_dir: str | None = None,
        publish: bool | None = None) -> dict[str, float]:  # fmt: skip
    detector = instantiate(cfg.detector)
    if not hasattr(detector, "model") or detector.model.head != "centernet":
        raise ValueError("task=fit_verifier fits a centernet CNN detector's verifier: use e.g. detector=cnn_moon")
    if detector.verifier is not None:
        raise ValueError("task=fit_verifier: detector.verifier is set; fit on the detector's own peaks "
                         "(detector.verifier=null)")  # fmt: skip
    folder, _ = dataset_folder(cfg, split)
    frames, truth = read_dataset(folder)
    images = [cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE) for p in frames["image"]]
    truths = [truth[truth["frame"] == f] for f in frames["frame"]]
    X, y, frame = labelled_candidates(detector, images, truths, candidate_threshold, tau_px, min_diameter_px)
    fit_rows, val_rows = holdout_split(len(frames), val_fraction, seed)
    fit_mask, val_mask = np.isin(frame, sorted(fit_rows)), np.isin(frame, sorted(val_rows))
    model, losses = fit_verifier(X[fit_mask], y[fit_mask], hidden=hidden, epochs=epochs, lr=lr,
                                 weight_decay=weight_decay, seed=seed, candidate_threshold=candidate_threshold,
                                 min_diameter_px=min_diameter_px)  # fmt: skip
    with torch.no_grad():
        val_loss = float(torch.nn.functional.cross_entropy(model(torch.as_tensor(X[val_mask])),
                                                           torch.as_tensor(y[val_mask])))  # fmt: skip
    path = model.save(output)
    table = retention(model, X[val_mask], y[val_mask], list(min_ratios or [0.3, 0.5, 1.0]))
    counts = {c: int((y == i).sum()) for i, c in enumerate(CLASSES)}
    print(f"\n{len(images)} images ({len(val_rows)} held out), {len(y)} candidates >= heat {candidate_threshold:g}: "
          + ", ".join(f"{n} {c}" for c, n in counts.items()))  # fmt: skip
    print(f"loss: fitted {losses[-1]:.4f}, held out {val_loss:.4f}; written to {path}")
    print("held-out candidates kept, by min_ratio:\n" + table.to_string(float_format=lambda v: f"{v:.3f}"))
    fig, ax = plt.subplots(figsize=(5, 3.2))
    ax.plot(np.arange(1, len(losses) + 1), losses, label="fitted frames")
    ax.axhline(val_loss, color="C1", ls="--", label="held-out frames (end)")
    ax.set(xlabel="epoch", ylabel="cross-entropy", title="candidate verifier")
    ax.legend()
    fig.tight_layout()
    publishing.publish(tracker, publish_dir, {"retention.csv": (table, {"index_label": "min_ratio"}),
                                              "loss.png": fig}, flag=publish)  # fmt: skip
    tracker.log_artifact(Path(path))
    metrics = {"fit_loss": losses[-1], "val_loss": val_loss, **{f"candidates_{c}": float(n) for c, n in counts.items()}}
    for ratio, row in table.iterrows():
        metrics.update({f"at{ratio:g}_{k}": float(v) for k, v in row.items()})
    return metrics

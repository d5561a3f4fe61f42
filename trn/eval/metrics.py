"""Detections scored against the labelled catalog craters of each image: one-to-one matching within a
pixel threshold (Hungarian), precision / recall / F1 (overall and by diameter bin), and the center
residual statistics the paper reports (mean radial error, its std, x/y bias)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.optimize import linear_sum_assignment

DIAMETER_BINS_PX = (10.0, 20.0, 40.0, 80.0, np.inf)


def match(det_xy: np.ndarray, true_xy: np.ndarray, tau_px: float) -> tuple[np.ndarray, np.ndarray]:
    """Index pairs (detection, truth) of a minimum-distance one-to-one matching, all within tau_px."""
    if len(det_xy) == 0 or len(true_xy) == 0:
        return np.zeros(0, int), np.zeros(0, int)
    d = np.linalg.norm(det_xy[:, None, :] - true_xy[None, :, :], axis=-1)
    cost = np.where(d <= tau_px, d, 1e6)
    i, j = linear_sum_assignment(cost)
    keep = d[i, j] <= tau_px
    return i[keep], j[keep]


def score_images(
    detections: dict[int, pd.DataFrame], truth: pd.DataFrame, tau_px: float = 2.0, min_diameter_px: float = 10.0
) -> tuple[dict[str, float], pd.DataFrame]:
    """Metrics over all images. `truth` has frame, x, y, a (semi-axis, px); detections per frame have x, y.

    Craters smaller than min_diameter_px are matched too (a detection of one is not a false alarm) but
    are not counted in recall or the residuals: the score is for craters >= min_diameter_px."""
    rows = []
    n_det = n_fp = 0
    for frame, tr in truth.groupby("frame"):
        det = detections.get(int(frame), pd.DataFrame(columns=["x", "y"]))
        i, j = match(det[["x", "y"]].to_numpy(float), tr[["x", "y"]].to_numpy(float), tau_px)
        n_det += len(det)
        n_fp += len(det) - len(i)
        diam = 2.0 * tr["a"].to_numpy()
        hit = np.zeros(len(tr), bool)
        hit[j] = True
        dx = np.full(len(tr), np.nan)
        dy = np.full(len(tr), np.nan)
        dx[j] = det["x"].to_numpy(float)[i] - tr["x"].to_numpy()[j]
        dy[j] = det["y"].to_numpy(float)[i] - tr["y"].to_numpy()[j]
        rows.append(pd.DataFrame({"frame": frame, "diameter_px": diam, "hit": hit, "dx": dx, "dy": dy}))
    frames_without_truth = set(detections) - set(truth["frame"].astype(int))
    for frame in frames_without_truth:
        n_det += len(detections[frame])
        n_fp += len(detections[frame])
    table = pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=["diameter_px", "hit", "dx", "dy"])
    big = table[table["diameter_px"] >= min_diameter_px]
    tp_big = int(big["hit"].sum())
    # Precision for the scored sizes: hits on scored craters against those hits plus the false alarms.
    precision = tp_big / (tp_big + n_fp) if (tp_big + n_fp) else float("nan")
    recall = tp_big / len(big) if len(big) else float("nan")
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else float("nan")
    hits = big[big["hit"]]
    radial = np.hypot(hits["dx"], hits["dy"])
    metrics = {
        "precision": precision, "recall": recall, "f1": f1, "matches": float(len(hits)),
        "truth": float(len(big)), "detections": float(n_det), "false_alarms": float(n_fp),
        "radial_mean_px": float(radial.mean()) if len(hits) else float("nan"),
        "radial_std_px": float(radial.std()) if len(hits) else float("nan"),
        "dx_mean_px": float(hits["dx"].mean()) if len(hits) else float("nan"),
        "dy_mean_px": float(hits["dy"].mean()) if len(hits) else float("nan"),
        "dx_std_px": float(hits["dx"].std()) if len(hits) else float("nan"),
        "dy_std_px": float(hits["dy"].std()) if len(hits) else float("nan"),
    }  # fmt: skip
    bins = pd.cut(table["diameter_px"], [0, *DIAMETER_BINS_PX], right=False)
    by_bin = (
        table.groupby(bins, observed=False)["hit"]
        .agg(["size", "mean"])
        .rename(columns={"size": "truth", "mean": "recall"})
    )
    return metrics, by_bin

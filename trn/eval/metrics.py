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


def crater_table(detections: dict[int, pd.DataFrame], truth: pd.DataFrame,
                 tau_px: float = 2.0) -> tuple[pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """One row per true crater (frame, diameter_px, hit, dx, dy: detection - truth where matched) and one
    row per image (frame, detections, false_alarms). Tables of image subsets concatenate exactly."""
    rows, counts = [], []
    for frame, tr in truth.groupby("frame"):
        det = detections.get(int(frame), pd.DataFrame(columns=["x", "y"]))
        i, j = match(det[["x", "y"]].to_numpy(float), tr[["x", "y"]].to_numpy(float), tau_px)
        counts.append((int(frame), len(det), len(det) - len(i)))
        hit = np.zeros(len(tr), bool)
        hit[j] = True
        dx = np.full(len(tr), np.nan)
        dy = np.full(len(tr), np.nan)
        dx[j] = det["x"].to_numpy(float)[i] - tr["x"].to_numpy()[j]
        dy[j] = det["y"].to_numpy(float)[i] - tr["y"].to_numpy()[j]
        rows.append(pd.DataFrame({"frame": int(frame), "diameter_px": 2.0 * tr["a"].to_numpy(), "hit": hit,
                                  "dx": dx, "dy": dy}))  # fmt: skip
    for frame in sorted(set(detections) - set(truth["frame"].astype(int))):  # no catalog crater in view
        counts.append((int(frame), len(detections[frame]), len(detections[frame])))
    dtypes = {"frame": int, "diameter_px": float, "hit": bool, "dx": float, "dy": float}
    empty = pd.DataFrame({c: pd.Series(dtype=t) for c, t in dtypes.items()})
    table = pd.concat(rows, ignore_index=True) if rows else empty
    return table, pd.DataFrame(counts, columns=["frame", "detections", "false_alarms"])


def metrics_from_table(table: pd.DataFrame, counts: pd.DataFrame,
                       min_diameter_px: float = 10.0) -> tuple[dict[str, float], pd.DataFrame]:  # fmt: skip
    """Precision, recall, F1 and residual statistics for craters >= min_diameter_px, and recall by size.

    Craters smaller than min_diameter_px are matched too (a detection of one is not a false alarm) but
    are not counted in recall or the residuals: the score is for craters >= min_diameter_px."""
    n_det, n_fp = int(counts["detections"].sum()), int(counts["false_alarms"].sum())
    big = table[table["diameter_px"] >= min_diameter_px]
    tp_big = int(big["hit"].sum())
    # Precision for the scored sizes: hits on scored craters against those hits plus the false alarms.
    precision = tp_big / (tp_big + n_fp) if (tp_big + n_fp) else float("nan")
    recall = tp_big / len(big) if len(big) else float("nan")
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else float("nan")
    hits = big[big["hit"]]
    radial = np.hypot(hits["dx"], hits["dy"])
    nan = float("nan")
    metrics = {
        "precision": precision, "recall": recall, "f1": f1, "matches": float(len(hits)),
        "truth": float(len(big)), "detections": float(n_det), "false_alarms": float(n_fp),
        "false_detection_rate": n_fp / n_det if n_det else nan,
        "radial_mean_px": float(radial.mean()) if len(hits) else nan,
        "radial_std_px": float(radial.std()) if len(hits) else nan,
        "dx_mean_px": float(hits["dx"].mean()) if len(hits) else nan,
        "dy_mean_px": float(hits["dy"].mean()) if len(hits) else nan,
        "dx_std_px": float(hits["dx"].std()) if len(hits) else nan,
        "dy_std_px": float(hits["dy"].std()) if len(hits) else nan,
        # per-axis sigma pooled over x and y: what a measurement covariance R needs
        "sigma_px": float(np.sqrt(np.mean(np.concatenate([hits["dx"], hits["dy"]]) ** 2))) if len(hits) else nan,
    }  # fmt: skip
    bins = pd.cut(table["diameter_px"], [0, *DIAMETER_BINS_PX], right=False)
    by_bin = (
        table.groupby(bins, observed=False)["hit"]
        .agg(["size", "mean"])
        .rename(columns={"size": "truth", "mean": "recall"})
    )
    return metrics, by_bin


def score_images(
    detections: dict[int, pd.DataFrame], truth: pd.DataFrame, tau_px: float = 2.0, min_diameter_px: float = 10.0
) -> tuple[dict[str, float], pd.DataFrame]:
    """Metrics over all images. `truth` has frame, x, y, a (semi-axis, px); detections per frame have x, y."""
    table, counts = crater_table(detections, truth, tau_px)
    return metrics_from_table(table, counts, min_diameter_px)

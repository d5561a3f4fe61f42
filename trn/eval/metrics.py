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


def crater_table(detections: dict[int, pd.DataFrame], truth: pd.DataFrame, tau_px: float = 2.0,
                 size: tuple[int, int] = (256, 256), min_diameter_px: float = 10.0,
                 ) -> tuple[pd.DataFrame, pd.DataFrame]:  # fmt: skip
    """One row per true crater (frame, diameter_px, hit, dx, dy: detection - truth where matched; relief
    from the labels, NaN if unknown; in_frame: the whole rim inside the (width, height) image) and one row
    per image (frame, detections, false_alarms, off_centre: the false alarms that lie inside half the radius
    of a catalog crater, i.e. detections of a catalog crater with the centre off by more than tau -- a
    detector's centring, not its finding, failed there; sized_detections, sized_false_alarms: those of
    detections at least min_diameter_px across, where a detection has a size). Tables of image subsets
    concatenate exactly."""
    rows, counts = [], []
    for frame, tr in truth.groupby("frame"):
        det = detections.get(int(frame), pd.DataFrame(columns=["x", "y"]))
        P, T = det[["x", "y"]].to_numpy(float), tr[["x", "y"]].to_numpy(float)
        i, j = match(P, T, tau_px)
        big = _sized(det, min_diameter_px)
        counts.append((int(frame), len(det), len(det) - len(i), _off_centre(P, i, T, tr["a"].to_numpy(float)),
                       int(big.sum()), int(big.sum() - big[i].sum())))  # fmt: skip
        hit = np.zeros(len(tr), bool)
        hit[j] = True
        dx = np.full(len(tr), np.nan)
        dy = np.full(len(tr), np.nan)
        dx[j] = det["x"].to_numpy(float)[i] - tr["x"].to_numpy()[j]
        dy[j] = det["y"].to_numpy(float)[i] - tr["y"].to_numpy()[j]
        a = tr["a"].to_numpy(float)
        in_frame = rim_in_frame(tr["x"].to_numpy(float), tr["y"].to_numpy(float), a, size)
        relief = tr["relief"].to_numpy(float) if "relief" in tr else np.full(len(tr), np.nan)
        rows.append(pd.DataFrame({"frame": int(frame), "diameter_px": 2.0 * a, "hit": hit, "dx": dx, "dy": dy,
                                  "relief": relief, "in_frame": in_frame}))  # fmt: skip
    for frame in sorted(set(detections) - set(truth["frame"].astype(int))):  # no catalog crater in view
        n_big = int(_sized(detections[frame], min_diameter_px).sum())
        counts.append((int(frame), len(detections[frame]), len(detections[frame]), 0, n_big, n_big))
    dtypes = {"frame": int, "diameter_px": float, "hit": bool, "dx": float, "dy": float, "relief": float,
              "in_frame": bool}  # fmt: skip
    empty = pd.DataFrame({c: pd.Series(dtype=t) for c, t in dtypes.items()})
    table = pd.concat(rows, ignore_index=True) if rows else empty
    columns = ["frame", "detections", "false_alarms", "off_centre", "sized_detections", "sized_false_alarms"]
    return table, pd.DataFrame(counts, columns=columns)


def rim_in_frame(x: np.ndarray, y: np.ndarray, a: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Whether each circle (centre x, y, radius a) lies wholly inside the (width, height) image."""
    return (x - a >= 0) & (y - a >= 0) & (x + a <= size[0] - 1) & (y + a <= size[1] - 1)


def _sized(det: pd.DataFrame, min_diameter_px: float) -> np.ndarray:
    """Which detections are at least min_diameter_px across (all of them when they carry no size)."""
    if "a" not in det:
        return np.ones(len(det), bool)
    return 2.0 * det["a"].to_numpy(float) >= min_diameter_px


def _off_centre(P: np.ndarray, matched: np.ndarray, T: np.ndarray, a: np.ndarray) -> int:
    """How many unmatched detections P (not in `matched`) lie within half the radius a of a true crater T."""
    free = np.setdiff1d(np.arange(len(P)), matched)
    if not len(free) or not len(T):
        return 0
    d = np.hypot(P[free, None, 0] - T[None, :, 0], P[free, None, 1] - T[None, :, 1])
    return int((d <= 0.5 * a[None]).any(axis=1).sum())


def scored(table: pd.DataFrame, min_diameter_px: float = 10.0, min_relief: float | None = None,
           in_frame: bool = False) -> pd.Series:  # fmt: skip
    """The craters a score counts: >= min_diameter_px; with min_relief, only those keeping that much of a
    fresh crater's relief (unknown relief counts); with in_frame, only those whose whole rim is in the
    image (the challenge's and the paper's "fully observable" craters)."""
    keep = table["diameter_px"] >= min_diameter_px
    if min_relief is not None and "relief" in table:
        keep &= ~(table["relief"] < min_relief)
    if in_frame and "in_frame" in table:
        keep &= table["in_frame"].astype(bool)
    return keep


def metrics_from_table(table: pd.DataFrame, counts: pd.DataFrame, min_diameter_px: float = 10.0,
                       min_relief: float | None = None, in_frame: bool = False,
                       ) -> tuple[dict[str, float], pd.DataFrame]:  # fmt: skip
    """Precision, recall, F1 and residual statistics for the scored craters (see `scored`), and recall by
    size (of the craters passing the relief and frame rules).

    Every crater is matched (a detection of an unscored one is not a false alarm), but only the scored
    ones count in recall, in precision's hits and in the residuals."""
    n_det, n_fp = int(counts["detections"].sum()), int(counts["false_alarms"].sum())
    n_off = int(counts["off_centre"].sum()) if "off_centre" in counts else 0
    big = table[scored(table, min_diameter_px, min_relief, in_frame)]
    tp_big = int(big["hit"].sum())
    # Precision for the scored sizes: hits on scored craters against those hits plus the false alarms.
    precision = tp_big / (tp_big + n_fp) if (tp_big + n_fp) else float("nan")
    # and against the false alarms of the scored sizes only (a saturated surface's many small detections of
    # craters the catalog does not list, or centred more than tau off, weigh nothing on a >= 10 px score)
    n_fp_sized = int(counts["sized_false_alarms"].sum()) if "sized_false_alarms" in counts else n_fp
    precision_sized = tp_big / (tp_big + n_fp_sized) if (tp_big + n_fp_sized) else float("nan")
    recall = tp_big / len(big) if len(big) else float("nan")
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else float("nan")
    hits = big[big["hit"]]
    radial = np.hypot(hits["dx"], hits["dy"])
    nan = float("nan")
    metrics = {
        "precision": precision, "recall": recall, "f1": f1, "matches": float(len(hits)),
        "precision_sized": precision_sized, "false_alarms_sized": float(n_fp_sized),
        "truth": float(len(big)), "detections": float(n_det), "false_alarms": float(n_fp),
        "false_detection_rate": n_fp / n_det if n_det else nan,
        # of the false alarms, those on a catalog crater with the centre off by more than tau
        "false_alarms_off_centre": float(n_off), "off_centre_fraction": n_off / n_fp if n_fp else nan,
        "radial_mean_px": float(radial.mean()) if len(hits) else nan,
        "radial_std_px": float(radial.std()) if len(hits) else nan,
        "dx_mean_px": float(hits["dx"].mean()) if len(hits) else nan,
        "dy_mean_px": float(hits["dy"].mean()) if len(hits) else nan,
        "dx_std_px": float(hits["dx"].std()) if len(hits) else nan,
        "dy_std_px": float(hits["dy"].std()) if len(hits) else nan,
        # per-axis sigma pooled over x and y: what a measurement covariance R needs
        "sigma_px": float(np.sqrt(np.mean(np.concatenate([hits["dx"], hits["dy"]]) ** 2))) if len(hits) else nan,
    }  # fmt: skip
    rules = table[scored(table, 0.0, min_relief, in_frame)]
    bins = pd.cut(rules["diameter_px"], [0, *DIAMETER_BINS_PX], right=False)
    by_bin = (
        rules.groupby(bins, observed=False)["hit"]
        .agg(["size", "mean"])
        .rename(columns={"size": "truth", "mean": "recall"})
    )
    return metrics, by_bin


def score_images(
    detections: dict[int, pd.DataFrame],
    truth: pd.DataFrame,
    tau_px: float = 2.0,
    min_diameter_px: float = 10.0,
    min_relief: float | None = None,
    in_frame: bool = False,
    size: tuple[int, int] = (256, 256),
) -> tuple[dict[str, float], pd.DataFrame]:
    """Metrics over all images. `truth` has frame, x, y, a (semi-axis, px) and optionally relief;
    detections per frame have x, y."""
    table, counts = crater_table(detections, truth, tau_px, size, min_diameter_px)
    return metrics_from_table(table, counts, min_diameter_px, min_relief, in_frame)


def ar1_fit(errors: pd.DataFrame, value: str = "dx", track: str = "catalog_row", time: str = "frame",
            dt: float = 1.0) -> dict[str, float]:  # fmt: skip
    """An AR(1) (first-order Gauss-Markov) model of measurement errors along tracks: e_k+1 = rho e_k + w.

    `errors` has one row per observation: the track it belongs to (e.g. the catalog crater), its time
    index and the error `value`. rho is the pooled lag-1 least-squares coefficient over pairs of
    observations one step apart on the same track (gaps break a pair, never bridge it); sigma is the
    errors' RMS (the stationary standard deviation), tau = -dt / ln(rho) the correlation time (0 for
    rho <= 0, inf for rho >= 1). Returns rho, sigma, tau_s and the number of pairs used."""
    missing = [c for c in (value, track, time) if c not in errors]
    if missing:
        raise KeyError(f"ar1_fit: the error table has no column(s) {missing}; it has {list(errors.columns)}")
    e = errors[[track, time, value]].dropna().sort_values([track, time])
    same = (e[track].to_numpy()[1:] == e[track].to_numpy()[:-1]) & (np.diff(e[time].to_numpy()) == 1)
    prev, nxt = e[value].to_numpy()[:-1][same], e[value].to_numpy()[1:][same]
    if len(prev) < 2:
        raise ValueError(f"ar1_fit: {len(prev)} consecutive pairs in `{value}` along `{track}`: need at least 2")
    rho = float(prev @ nxt / (prev @ prev))
    tau = 0.0 if rho <= 0 else (np.inf if rho >= 1 else float(-dt / np.log(rho)))
    return {"rho": rho, "sigma": float(np.sqrt(np.mean(e[value].to_numpy() ** 2))), "tau_s": tau,
            "pairs": float(len(prev))}  # fmt: skip

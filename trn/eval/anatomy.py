"""Where a detector's misses are: the anatomy behind a recall over every catalog crater in the frame.

A recall says how many craters were missed, not which, nor why. Each catalog crater at least `min_diameter_px`
across with its whole rim in the frame gets, besides hit or missed (the scorer's one-to-one match within tau):

- `off_centre`: missed, but a detection that matched no crater lies within half its radius -- the detector
  found it and centred it more than tau off (its centring failed, not its finding; the rule of `crater_table`'s
  off-centre false alarms);
- `nested`: its centre lies inside a catalog crater at least `nest_ratio` times its radius -- a crater on the
  wall or floor of a larger one, whose rim the larger one's shading and rim cross;
- its relief (the fraction of a fresh crater's rim-to-floor relief it keeps, from the labels) and radius.

Recall by these splits says which craters a better detector must find: `eval_detector` writes them
(misses.csv) and logs the shares as metrics."""

from __future__ import annotations

import numpy as np
import pandas as pd

from trn.eval.metrics import match, rim_in_frame

#: a crater is nested in a catalog crater at least this many times its radius whose rim encloses its centre
NEST_RATIO = 1.5
RADIUS_EDGES_PX = (5.0, 6.0, 7.0, 10.0, 20.0, np.inf)
RELIEF_EDGES = (0.0, 0.2, 0.3, 0.5, 1.0 + 1e-9)


def crater_anatomy(detections: dict[int, pd.DataFrame], truth: pd.DataFrame, tau_px: float = 2.0,
                   size: tuple[int, int] = (256, 256), min_diameter_px: float = 10.0,
                   nest_ratio: float = NEST_RATIO) -> pd.DataFrame:  # fmt: skip
    """One row per catalog crater >= min_diameter_px with its whole rim in the (width, height) frame: frame, x,
    y, radius_px, relief (NaN if unknown), hit, off_centre, nested, nearest_radii (the distance of the nearest
    detection that matched no crater, in the crater's radii; inf without one)."""
    rows = []
    for frame, tr in truth.groupby("frame"):
        det = detections.get(int(frame), pd.DataFrame(columns=["x", "y"]))
        P, T = det[["x", "y"]].to_numpy(float), tr[["x", "y"]].to_numpy(float)
        a = tr["a"].to_numpy(float)
        i, j = match(P, T, tau_px)
        hit = np.zeros(len(T), bool)
        hit[j] = True
        d = np.hypot(*(T[:, None, :] - T[None, :, :]).transpose(2, 0, 1))  # (crater, other crater)
        nested = ((d < a[None, :]) & (a[None, :] >= nest_ratio * a[:, None])).any(axis=1)
        free = np.delete(P, i, axis=0)  # the detections no crater took
        if len(free):
            nearest = np.hypot(*(T[:, None, :] - free[None, :, :]).transpose(2, 0, 1)).min(axis=1) / a
        else:
            nearest = np.full(len(T), np.inf)
        keep = rim_in_frame(T[:, 0], T[:, 1], a, size) & (2.0 * a >= min_diameter_px)
        relief = tr["relief"].to_numpy(float) if "relief" in tr else np.full(len(tr), np.nan)
        rows.append(pd.DataFrame({"frame": int(frame), "x": T[:, 0], "y": T[:, 1], "radius_px": a, "relief": relief,
                                  "hit": hit, "off_centre": ~hit & (nearest <= 0.5), "nested": nested,
                                  "nearest_radii": nearest})[keep])  # fmt: skip
    columns = ["frame", "x", "y", "radius_px", "relief", "hit", "off_centre", "nested", "nearest_radii"]
    return pd.concat(rows, ignore_index=True) if rows else pd.DataFrame(columns=columns)


def anatomy_metrics(table: pd.DataFrame) -> dict[str, float]:
    """The shares a recall hides: recall of the nested craters and of the rest, the nested share of the craters
    and of the misses, and the misses with a detection within half a radius (off-centre) or none nearer (the
    rest of the misses: unseen)."""
    nan = float("nan")
    miss = table[~table["hit"]]

    def share(mask: pd.Series, of: pd.DataFrame) -> float:
        return float(mask.sum() / len(of)) if len(of) else nan

    def recall(part: pd.DataFrame) -> float:
        return float(part["hit"].mean()) if len(part) else nan

    return {"craters": float(len(table)), "misses": float(len(miss)),
            "nested_fraction": share(table["nested"], table),
            "recall_nested": recall(table[table["nested"]]), "recall_not_nested": recall(table[~table["nested"]]),
            "misses_nested_fraction": share(miss["nested"], miss),
            "misses_off_centre_fraction": share(miss["off_centre"], miss),
            "misses_unseen_fraction": share(~miss["off_centre"], miss)}  # fmt: skip


def anatomy_bins(table: pd.DataFrame) -> pd.DataFrame:
    """Recall and the misses' shares by radius bin and by relief bin, each split nested / not nested: columns
    craters, recall, off_centre (share of the misses), unseen (share of the misses with no detection within half
    a radius)."""

    def stats(g: pd.DataFrame) -> pd.Series:
        miss = g[~g["hit"]]
        return pd.Series({"craters": len(g), "recall": g["hit"].mean() if len(g) else np.nan,
                          "off_centre": miss["off_centre"].mean() if len(miss) else np.nan,
                          "unseen": (~miss["off_centre"]).mean() if len(miss) else np.nan})  # fmt: skip

    parts = {}
    for name, column, edges in (("radius_px", "radius_px", RADIUS_EDGES_PX), ("relief", "relief", RELIEF_EDGES)):
        bins = pd.cut(table[column], list(edges), right=False)
        for (b, nested), g in table.groupby([bins, table["nested"]], observed=False):
            parts[(name, str(b), "nested" if nested else "not nested")] = stats(g)
    out = pd.DataFrame(parts).T
    out.index.names = ["by", "bin", "where"]
    return out

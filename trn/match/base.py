"""What every matcher returns, and the common-translation consensus both can use."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Matches:
    det: np.ndarray  # row positions in the detections table
    cat: np.ndarray  # row positions in the predicted-projections table
    translation: np.ndarray | None = None  # the common image-plane offset detections - predictions, px

    def __len__(self) -> int:
        return len(self.det)

    @classmethod
    def empty(cls) -> Matches:
        return cls(np.zeros(0, np.int64), np.zeros(0, np.int64))

    def subset(self, keep: np.ndarray) -> Matches:
        return Matches(self.det[keep], self.cat[keep], self.translation)


def n_rows(table) -> int:
    """Row count of a table: a DataFrame or a dict of equal-length arrays (the filter's hot loop)."""
    return len(table["x"]) if "x" in table else 0


def xy(table) -> np.ndarray:
    if not n_rows(table):
        return np.zeros((0, 2))
    return np.column_stack([np.asarray(table["x"], dtype=float), np.asarray(table["y"], dtype=float)])


def consensus(offsets: np.ndarray, tolerance_px: float) -> tuple[np.ndarray, np.ndarray]:
    """Pairs whose offset agrees with the median offset within tolerance_px (a wrong pair moves by the
    distance between two unrelated craters, a right one by the shared pose error). Returns (keep, median)."""
    if len(offsets) == 0:
        return np.zeros(0, bool), np.zeros(2)
    t = np.median(offsets, axis=0)
    return np.linalg.norm(offsets - t, axis=1) <= tolerance_px, t


def dominant_translation(det_xy: np.ndarray, pred_xy: np.ndarray, radius_px: float, tolerance_px: float):
    """The image-plane shift that lines up the most detection/prediction pairs, searched among all pairs
    closer than radius_px: a vote of their offsets on a grid of tolerance_px cells (3x3 neighbourhoods),
    refined to the mean of the offsets near the winner. Returns (shift, votes); shift is None if no pair."""
    if len(det_xy) == 0 or len(pred_xy) == 0:
        return None, 0
    d = det_xy[:, None, :] - pred_xy[None, :, :]
    cand = d[np.linalg.norm(d, axis=-1) <= radius_px]
    if len(cand) == 0:
        return None, 0
    n = int(np.ceil(2 * radius_px / tolerance_px)) + 1
    edges = np.linspace(-radius_px - tolerance_px / 2, radius_px + tolerance_px / 2, n + 1)
    hist, _, _ = np.histogram2d(cand[:, 0], cand[:, 1], bins=[edges, edges])
    padded = np.pad(hist, 1)
    votes = sum(padded[1 + i : 1 + i + n, 1 + j : 1 + j + n] for i in (-1, 0, 1) for j in (-1, 0, 1))
    # Ties (a cluster seen from its neighbours) go to the cell that holds the offsets itself.
    i, j = np.unravel_index(int(np.argmax(votes * (len(cand) + 1) + hist)), votes.shape)
    center = np.array([(edges[i] + edges[i + 1]) / 2, (edges[j] + edges[j + 1]) / 2])
    near = np.linalg.norm(cand - center, axis=1) <= 1.5 * tolerance_px
    if not near.any():
        return None, 0
    shift = cand[near].mean(axis=0)
    near = np.linalg.norm(cand - shift, axis=1) <= tolerance_px
    return (cand[near].mean(axis=0) if near.any() else shift), int(near.sum())

"""The paper's mc_5km association: linear assignment on image-plane position and apparent diameter,
a relaxed threshold for the first frames then a tight one, then a common-translation consensus check."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment

from trn.match.base import Matches, consensus, dominant_translation, n_rows, xy

_BIG = 1e9


class HungarianMatcher:
    def __init__(
        self,
        relaxed_px: float = 30.0,
        tight_px: float = 4.0,
        relaxed_frames: int = 10,
        diameter_weight: float = 0.25,
        max_diameter_ratio: float = 1.6,
        consensus_px: float = 2.5,
        min_votes: int = 3,
    ):
        self.relaxed_px, self.tight_px, self.relaxed_frames = float(relaxed_px), float(tight_px), int(relaxed_frames)
        self.w, self.max_ratio = float(diameter_weight), float(max_diameter_ratio)
        self.consensus_px, self.min_votes = float(consensus_px), int(min_votes)

    def threshold(self, k: int) -> float:
        return self.relaxed_px if k < self.relaxed_frames else self.tight_px

    def match(self, detections, predicted, k: int = 0) -> Matches:
        if n_rows(detections) == 0 or n_rows(predicted) == 0:
            return Matches.empty()
        D, Pp = xy(detections), xy(predicted)
        shift = np.zeros(2)
        if k < self.relaxed_frames:
            # A large prior error moves every prediction by about the same amount: find that shift by
            # vote first, so the assignment compares like with like.
            t, votes = dominant_translation(D, Pp, self.relaxed_px, self.consensus_px)
            if t is None or votes < min(self.min_votes, len(D), len(Pp)):
                return Matches.empty()
            shift = t
        dist = np.linalg.norm(D[:, None, :] - (Pp[None, :, :] + shift), axis=-1)
        a_det = np.asarray(detections["a"], dtype=float)[:, None]
        a_pred = np.asarray(predicted["a"], dtype=float)[None, :]
        known = np.isfinite(a_det) & np.isfinite(a_pred) & (a_pred > 0)
        dd = np.where(known, np.abs(2 * a_det - 2 * a_pred), 0.0)
        ratio = np.where(known, np.maximum(a_det, a_pred) / np.maximum(np.minimum(a_det, a_pred), 1e-9), 1.0)
        cost = dist + self.w * dd
        cost[(dist > self.tight_px) | (ratio > self.max_ratio)] = _BIG
        rows, cols = linear_sum_assignment(cost)
        ok = cost[rows, cols] < _BIG
        rows, cols = rows[ok], cols[ok]
        if len(rows) >= 2:  # consensus: every true pair shares one image-plane offset
            keep, t = consensus(D[rows] - Pp[cols], self.consensus_px)
            rows, cols = rows[keep], cols[keep]
            return Matches(rows.astype(np.int64), cols.astype(np.int64), t)
        return Matches(rows.astype(np.int64), cols.astype(np.int64), shift)

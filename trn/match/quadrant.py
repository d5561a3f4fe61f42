"""The paper's quadrant spread (Section III-A): four anchors at the quadrants of the image (a 25%
margin from the edges); for each, the nearest not-yet-chosen detection; accepted when a projected
catalog crater lies within tau px of it. Up to four well-spread fixes per frame: good geometry (GDOP)
at a fraction of the cost of a global assignment.

Three optional guards (off in the paper's form): during the first `relaxed_frames`, predictions are first
shifted by the dominant detection-prediction offset found within `relaxed_px` (a large prior error then
does not pair a detection with a neighbour of its crater); `walk` goes down each anchor's sorted list to
the nearest detection that *has* a catalog crater within tau (a false alarm or an uncatalogued crater
nearest an anchor then costs nothing); and a `consensus_px` check drops a fix whose offset disagrees
with the others'.
"""

from __future__ import annotations

import numpy as np

from trn.match.base import Matches, consensus, dominant_translation, n_rows, xy


class QuadrantMatcher:
    def __init__(self, tau_px: float = 3.0, margin: float = 0.25, width: int = 256, height: int = 256,
                 relaxed_px: float | None = None, relaxed_frames: int = 0, consensus_px: float | None = None,
                 min_votes: int = 3, walk: bool = False):  # fmt: skip
        m = float(margin)
        self.anchors = np.array([[m, m], [1 - m, m], [m, 1 - m], [1 - m, 1 - m]]) * [width - 1, height - 1]
        self.tau = float(tau_px)
        self.relaxed_px, self.relaxed_frames = relaxed_px, int(relaxed_frames)
        self.consensus_px, self.min_votes, self.walk = consensus_px, int(min_votes), bool(walk)

    def match(self, detections, predicted, k: int = 0) -> Matches:
        if n_rows(detections) == 0 or n_rows(predicted) == 0:
            return Matches.empty()
        D, Pp = xy(detections), xy(predicted)
        shift = np.zeros(2)
        if self.relaxed_px and k < self.relaxed_frames:
            t, votes = dominant_translation(D, Pp, float(self.relaxed_px), self.consensus_px or self.tau)
            if t is not None and votes >= self.min_votes:
                shift = t
        Pp = Pp + shift
        taken, det, cat = np.zeros(len(D), bool), [], []
        for anchor in self.anchors:
            order = np.argsort(np.linalg.norm(D - anchor, axis=1), kind="stable")
            free = order[~taken[order]]
            if len(free) == 0:
                break
            for i in free if self.walk else free[:1]:
                i = int(i)
                dist = np.linalg.norm(Pp - D[i], axis=1)
                j = int(np.argmin(dist))
                if dist[j] < self.tau and j not in cat:
                    taken[i] = True
                    det.append(i)
                    cat.append(j)
                    break
                if not self.walk:
                    taken[i] = True
        m = Matches(np.array(det, np.int64), np.array(cat, np.int64), shift)
        if self.consensus_px and len(m) >= 3:
            keep, _ = consensus(D[m.det] - (Pp[m.cat] - shift), float(self.consensus_px))
            m = m.subset(keep)
        return m

"""From the network's two probability maps to crater ellipses (the paper's Section II-C): threshold,
connected components of the center map, association with the rim contours around each center,
`cv2.fitEllipse`. Centers are refined to sub-pixel precision as the probability-weighted centroid."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd

COLUMNS = ["x", "y", "a", "b", "theta_deg", "score"]


def extract_craters(
    rim_prob: np.ndarray,
    center_prob: np.ndarray,
    rim_threshold: float = 0.5,
    center_threshold: float = 0.5,
    min_center_px: int = 2,
    rim_width_px: float = 2.0,
) -> pd.DataFrame:
    """Detections (x, y, a, b, theta_deg, score) from rim and center probabilities (H, W) in [0, 1].

    a, b are semi-axes in pixels (NaN when no rim contour surrounds the center); score is the center's
    peak probability.
    """
    centers = (center_prob >= center_threshold).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(centers, connectivity=8)
    rim = (rim_prob >= rim_threshold).astype(np.uint8)
    contours, _ = cv2.findContours(rim, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    contours = [c for c in contours if len(c) >= 5]
    areas = np.array([cv2.contourArea(c) for c in contours])
    fits = [cv2.fitEllipse(c) for c in contours]
    H, W = center_prob.shape
    rows = []
    for k in range(1, n):
        if stats[k, cv2.CC_STAT_AREA] < min_center_px:
            continue
        # Sub-pixel center: probability-weighted centroid over the component and its soft edge
        # (thresholding alone would cut the anti-aliased edge unevenly).
        x0, y0 = max(stats[k, 0] - 2, 0), max(stats[k, 1] - 2, 0)
        x1, y1 = min(stats[k, 0] + stats[k, 2] + 2, W), min(stats[k, 1] + stats[k, 3] + 2, H)
        lab = labels[y0:y1, x0:x1]
        p = center_prob[y0:y1, x0:x1] * ((lab == k) | (lab == 0))
        v, u = np.mgrid[y0:y1, x0:x1]
        x, y = float((p * u).sum() / p.sum()), float((p * v).sum() / p.sum())
        a = b = theta = np.nan
        around = sorted((i for i, c in enumerate(contours) if cv2.pointPolygonTest(c, (x, y), False) > 0),
                        key=lambda i: areas[i])  # fmt: skip
        # Only contours centred on this crater are its own (a merged blob of other rims is not).
        around = [i for i in around if np.hypot(fits[i][0][0] - x, fits[i][0][1] - y) < max(1.5, 0.1 * max(fits[i][1]))]
        if around:
            # The smallest contour around a center is its ring's inner edge; the ring's outer edge is the
            # next one with the same center, about two rim widths larger. Average them when both exist.
            (cx, cy), (iw, ih), angle = fits[around[0]]
            inner = np.array(sorted((iw, ih))) / 2.0
            axes = inner + rim_width_px / 2.0
            for i in around[1:3]:
                (ox, oy), (ow, oh), _ = fits[i]
                outer = np.array(sorted((ow, oh))) / 2.0
                if np.hypot(ox - cx, oy - cy) < 1.5 and np.all(np.abs(outer - inner - rim_width_px) < 1.5):
                    axes = (inner + outer) / 2.0
                    break
            b, a = float(axes[0]), float(axes[1])
            theta = float((angle if iw >= ih else angle + 90.0) % 180.0)
        rows.append((x, y, a, b, theta, float(center_prob[labels == k].max())))
    return pd.DataFrame(rows, columns=COLUMNS)

"""From the network's two probability maps to crater ellipses (the paper's Section II-C): threshold,
connected components of the center map, association with the rim contours around each center,
`cv2.fitEllipse`. Centers are refined to sub-pixel precision as the probability-weighted centroid.

A large crater's center is a weak cue (a 2 px disk in the middle of a wide, often flat floor) while its rim
is a strong one, so a closed rim ring with no center detection inside it is a detection too: its center is
that of the ellipse fitted to the ring (hundreds of points, so sub-pixel)."""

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
    rim_only_min_px: float | None = 8.0,
    ring_residual_px: float = 1.75,
    ring_coverage: float = 0.85,
    ring_score: float = 0.6,
    ring_axis_ratio: float = 0.8,
    drop_border: bool = True,
) -> pd.DataFrame:
    """Detections (x, y, a, b, theta_deg, score) from rim and center probabilities (H, W) in [0, 1].

    a, b are semi-axes in pixels (NaN when no rim contour surrounds the center); score is the center's
    peak probability (for a rim-only detection, the mean rim probability along its ellipse).
    Centers touching the frame edge are dropped (drop_border). Rim-only detections: closed rings with
    semi-major axis >= rim_only_min_px (None: off) whose contour points lie within ring_residual_px
    (median, after a robust refit) of the fitted ellipse all round (ring_coverage of the angles), nearly
    round (b/a >= ring_axis_ratio: the lens between two crossing rims is not), that lie on the rim map
    (mean rim probability along the ellipse >= ring_score) and that hold no center detection.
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
        x_, y_, w_, h_ = stats[k, :4]
        if drop_border and (x_ == 0 or y_ == 0 or x_ + w_ == W or y_ + h_ == H):
            continue  # a center disk cut by the frame edge: its centroid is pulled inwards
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
    if rim_only_min_px is not None:
        rows += rim_only_craters(contours, fits, rows, rim_prob, rim_only_min_px, ring_residual_px, ring_coverage,
                                 ring_score, ring_axis_ratio, rim_width_px)  # fmt: skip
    return pd.DataFrame(rows, columns=COLUMNS)


def ellipse_distance(pts: np.ndarray, fit) -> np.ndarray:
    """Approximate distance (px) of points (N, 2) from an ellipse ((cx, cy), (w, h), angle) of cv2, and
    each point's angle around the ellipse's center."""
    (cx, cy), (w, h), angle = fit
    t = np.deg2rad(angle)
    du, dv = pts[:, 0] - cx, pts[:, 1] - cy
    u, v = du * np.cos(t) + dv * np.sin(t), -du * np.sin(t) + dv * np.cos(t)
    rho = np.hypot(u / (w / 2), v / (h / 2))
    return np.abs(rho - 1.0) * np.sqrt(w * h) / 2, np.arctan2(v, u)


def fit_ring(contour: np.ndarray, iterations: int = 4):
    """A robust ellipse fit to a contour -- fit, drop the points far from it (a smaller crater's rim
    touching this one), refit -- with the inliers' median distance (px), the fraction of 36 angular
    sectors they cover (1.0: a closed ring) and the inlier fraction. None if it degenerates."""
    pts = contour.reshape(-1, 2).astype(np.float32)
    keep = np.ones(len(pts), bool)
    fit = None
    for _ in range(iterations):
        if keep.sum() < 12:
            return None
        fit = cv2.fitEllipse(pts[keep])
        (cx, cy), (w, h), _ = fit
        if not (np.isfinite([cx, cy, w, h]).all() and w > 0 and h > 0):
            return None
        d, _ = ellipse_distance(pts, fit)
        new = d < max(1.5, 2.5 * float(np.median(d[keep])))
        if (new == keep).all():
            break
        keep = new
    d, phi = ellipse_distance(pts[keep], fit)
    sectors = np.unique(((phi + np.pi) / (2 * np.pi) * 36).astype(int) % 36)
    return fit, float(np.median(d)), len(sectors) / 36.0, float(keep.mean())


def rim_only_craters(contours, fits, found, rim_prob, min_px, residual_px, coverage, min_score, axis_ratio,
                     rim_width_px, min_inliers: float = 0.6) -> list[tuple]:  # fmt: skip
    """Closed rim rings with no detection at their center: (x, y, a, b, theta, score) rows. A ring's inner
    and outer edges are two contours about one rim width apart with one center; they are averaged."""
    rings = []
    for c, fit in zip(contours, fits, strict=True):
        if max(fit[1]) / 2 < min_px or len(c) < 20:
            continue
        robust = fit_ring(c)
        if robust is None:
            continue
        ((cx, cy), (w, h), angle), residual, covered, inliers = robust
        if max(w, h) / 2 < min_px or min(w, h) / max(w, h) < axis_ratio:
            continue
        if residual <= residual_px and covered >= coverage and inliers >= min_inliers:
            rings.append((cx, cy, max(w, h) / 2, min(w, h) / 2, (angle if w >= h else angle + 90.0) % 180.0))
    rings.sort(key=lambda r: r[2])
    used = np.zeros(len(rings), bool)
    out = []
    taken = np.array([(r[0], r[1]) for r in found], float).reshape(-1, 2)
    for i, (cx, cy, a, b, theta) in enumerate(rings):
        if used[i]:
            continue
        used[i] = True
        x, y, axes = cx, cy, np.array([a, b]) + rim_width_px / 2.0  # an inner edge, until an outer one is found
        for j in range(i + 1, len(rings)):
            ox, oy, oa, ob, _ = rings[j]
            if not used[j] and np.hypot(ox - cx, oy - cy) < 1.5 and abs(oa - a - rim_width_px) < 1.5:
                used[j] = True
                x, y, axes = (cx + ox) / 2, (cy + oy) / 2, (np.array([a, b]) + np.array([oa, ob])) / 2
                break
        if len(taken) and np.min(np.hypot(*(taken - (x, y)).T)) < max(2.0, 0.1 * axes[0]):
            continue  # a crater the center map already found
        taken = np.vstack([taken, (x, y)])
        ring = cv2.ellipse2Poly((int(round(x)), int(round(y))), (int(round(axes[0])), int(round(axes[1]))),
                                int(round(theta)), 0, 360, 5)  # fmt: skip
        inside = (
            (ring[:, 0] >= 0) & (ring[:, 0] < rim_prob.shape[1]) & (ring[:, 1] >= 0) & (ring[:, 1] < rim_prob.shape[0])
        )
        score = float(rim_prob[ring[inside, 1], ring[inside, 0]].mean()) if inside.any() else 0.0
        if score < min_score:  # the contour of a merged blob, not a ring on the rim map
            continue
        out.append((float(x), float(y), float(axes[0]), float(axes[1]), float(theta), score))
    return out

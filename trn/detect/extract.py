"""From the network's two probability maps to crater ellipses (the paper's Section II-C): threshold,
connected components of the center map, association with the rim contours around each center,
`cv2.fitEllipse`. Centers are refined to sub-pixel precision as the probability-weighted centroid.

A large crater's center is a weak cue (a 2 px disk in the middle of a wide, often flat floor) while its rim
is a strong one, so a circle of the rim map with no center detection inside it is a detection too: found by
a Hough transform of the rim probabilities (robust to a rim broken by smaller craters), kept only if the
rim map covers it nearly all round, and refined by a robust ellipse fit to the rim pixels along it
(hundreds of points, so a sub-pixel center)."""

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
    rim_only_max_px: float | None = None,
    ring_support: float = 0.75,
    ring_hough_param2: float = 0.5,
    ring_axis_ratio: float = 0.8,
    drop_border: bool = True,
) -> pd.DataFrame:
    """Detections (x, y, a, b, theta_deg, score) from rim and center probabilities (H, W) in [0, 1].

    a, b are semi-axes in pixels (NaN when no rim contour surrounds the center); score is the center's
    peak probability (for a rim-only detection, the mean rim probability along its ellipse).
    Centers touching the frame edge are dropped (drop_border). Rim-only detections (see `rim_circles`):
    circles of radius rim_only_min_px (None: off) to rim_only_max_px (None: half the frame) wholly in the
    frame, on the rim map over >= ring_support of their length, nearly round after refinement (b/a >=
    ring_axis_ratio), with no center detection at their center.
    """
    centers = (center_prob >= center_threshold).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(centers, connectivity=8)
    rim = (rim_prob >= rim_threshold).astype(np.uint8)
    contours, _ = cv2.findContours(rim, cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
    contours = [c for c in contours if len(c) >= 5]
    areas = np.array([cv2.contourArea(c) for c in contours])
    fits = _LazyFits(contours)  # an ellipse only for the contours around some center
    boxes = np.array([cv2.boundingRect(c) for c in contours], float).reshape(-1, 4)  # x, y, w, h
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
        u, v = np.arange(x0, x1, dtype=float), np.arange(y0, y1, dtype=float)[:, None]
        x, y = float((p * u).sum() / p.sum()), float((p * v).sum() / p.sum())
        a = b = theta = np.nan
        # Contours whose bounding box holds the center, then the exact inside test on those alone.
        near = np.flatnonzero((boxes[:, 0] < x) & (x < boxes[:, 0] + boxes[:, 2] - 1)
                              & (boxes[:, 1] < y) & (y < boxes[:, 1] + boxes[:, 3] - 1))  # fmt: skip
        around = sorted((i for i in near if cv2.pointPolygonTest(contours[i], (x, y), False) > 0),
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
        own = labels[y_ : y_ + h_, x_ : x_ + w_] == k  # the component, within its bounding box
        rows.append((x, y, a, b, theta, float(center_prob[y_ : y_ + h_, x_ : x_ + w_][own].max())))
    if rim_only_min_px is not None:
        max_px = rim_only_max_px if rim_only_max_px is not None else min(H, W) / 2
        rows += rim_circles(rim_prob, rows, rim_only_min_px, max_px, ring_support, ring_hough_param2,
                            ring_axis_ratio, rim_threshold)  # fmt: skip
    return pd.DataFrame(rows, columns=COLUMNS)


class _LazyFits(dict):
    """cv2.fitEllipse of contour i, computed when first asked for."""

    def __init__(self, contours):
        super().__init__()
        self.contours = contours

    def __missing__(self, i):
        self[i] = fit = cv2.fitEllipse(self.contours[i])
        return fit


def ellipse_distance(pts: np.ndarray, fit) -> np.ndarray:
    """Approximate distance (px) of points (N, 2) from an ellipse ((cx, cy), (w, h), angle) of cv2."""
    (cx, cy), (w, h), angle = fit
    t = np.deg2rad(angle)
    du, dv = pts[:, 0] - cx, pts[:, 1] - cy
    u, v = du * np.cos(t) + dv * np.sin(t), -du * np.sin(t) + dv * np.cos(t)
    return np.abs(np.hypot(u / (w / 2), v / (h / 2)) - 1.0) * np.sqrt(w * h) / 2


def refine_ring(pts: np.ndarray, fit, band_px: float = 3.5, iterations: int = 5):
    """An ellipse ((cx, cy), (w, h), angle) fitted to the points (N, 2) within band_px of `fit`, refitted
    to those near the new fit, a few times: a start ~1 px off converges, and a smaller crater's rim
    touching this one (beyond the band) does not pull it. None if too few points or it degenerates."""
    pts = np.asarray(pts, np.float32)
    chosen = None
    for _ in range(iterations):
        inside = ellipse_distance(pts, fit) <= band_px
        if chosen is not None and np.array_equal(inside, chosen):
            break  # the same points as the last fit: every further fit would be this one
        chosen = inside
        near = pts[inside]
        if len(near) < 12:
            return None
        fit = cv2.fitEllipse(near)
        (cx, cy), (w, h), _ = fit
        if not (np.isfinite([cx, cy, w, h]).all() and w > 0 and h > 0):
            return None
    return fit


def circle_support(rim_prob: np.ndarray, x: float, y: float, r: float, threshold: float = 0.5, n: int = 90,
                   band_px: float = 1.5) -> tuple[float, bool]:  # fmt: skip
    """The fraction of a circle's length on the rim map (rim probability >= threshold within band_px of
    it, radially), and whether the whole circle is in the frame."""
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    H, W = rim_prob.shape
    radii = r + np.arange(-band_px, band_px + 1e-9, 0.5)[:, None]  # every radial offset at once: (offsets, n)
    u, v = x + radii * np.cos(t), y + radii * np.sin(t)
    ok = (u >= 0) & (u <= W - 1) & (v >= 0) & (v <= H - 1)
    hit = np.zeros(u.shape, bool)
    hit[ok] = rim_prob[np.rint(v[ok]).astype(int), np.rint(u[ok]).astype(int)] >= threshold
    on = hit.any(axis=0)
    whole = x - r >= 0 and y - r >= 0 and x + r <= W - 1 and y + r <= H - 1
    return float(on.mean()), bool(whole)


def rim_circles(rim_prob: np.ndarray, found: list, min_px: float, max_px: float, min_support: float = 0.75,
                hough_param2: float = 0.5, axis_ratio: float = 0.8,
                rim_threshold: float = 0.5) -> list[tuple]:  # fmt: skip
    """Craters the rim map shows but the center map missed: (x, y, a, b, theta_deg, score) rows, score
    being the circle's support. OpenCV's gradient Hough (the ALT variant: sub-pixel, few duplicates) on the
    rim probabilities proposes circles; each must lie on the rim map nearly all round and wholly in the
    frame; a robust ellipse fit to the rim pixels along it (`refine_ring`) gives the center and axes."""
    image = np.clip(rim_prob * 255.0, 0, 255).astype(np.uint8)
    circles = cv2.HoughCircles(image, cv2.HOUGH_GRADIENT_ALT, dp=1.0, minDist=8.0, param1=100.0,
                               param2=hough_param2, minRadius=int(min_px), maxRadius=int(np.ceil(max_px)))  # fmt: skip
    if circles is None:
        return []
    taken = np.array([(r[0], r[1]) for r in found], float).reshape(-1, 2)
    ys, xs = np.nonzero(rim_prob >= rim_threshold)
    out = []
    for x, y, r in circles[0]:
        support, whole = circle_support(rim_prob, float(x), float(y), float(r), rim_threshold)
        if support < min_support or not whole:
            continue
        fit = ring_fit_at(xs, ys, float(x), float(y), float(r))
        if fit is None:
            continue
        cx, cy, a, b, theta = fit
        if b / a < axis_ratio or abs(a - r) > 2.0 + 0.1 * r:
            continue
        if len(taken) and np.min(np.hypot(*(taken - (cx, cy)).T)) < max(2.0, 0.1 * a):
            continue  # a crater the center map (or a larger Hough vote) already found
        taken = np.vstack([taken, (cx, cy)])
        out.append((cx, cy, a, b, theta, support))
    return out


def ring_fit_at(xs: np.ndarray, ys: np.ndarray, x: float, y: float, r: float):
    """The ellipse `refine_ring` fits to the rim pixels (xs, ys) along the circle (x, y, r), as (cx, cy, a, b,
    theta_deg) with a >= b; None if it finds none."""
    # Only rim pixels near the circle can be within the fit's band (the fit moves ~1 px from its start;
    # the box leaves it room to grow 30 %): the same fit at a fraction of the cost.
    reach = 1.3 * r + 8.0
    box = (np.abs(xs - x) <= reach) & (np.abs(ys - y) <= reach)
    refined = refine_ring(np.stack([xs[box], ys[box]], axis=1), ((x, y), (2.0 * r, 2.0 * r), 0.0))
    if refined is None:
        return None
    (cx, cy), (w, h), angle = refined
    return float(cx), float(cy), max(w, h) / 2.0, min(w, h) / 2.0, float((angle if w >= h else angle + 90.0) % 180.0)

"""Craters from the `centernet` head's maps: local maxima of the centre heatmap (CenterNet, Zhou et al. 2019,
"Objects as points"), each with the radius read from the log-radius map at its peak.

The centre is refined to sub-pixel precision by fitting a parabola to the log of the heatmap through the
peak and its two neighbours on each axis (exact for the Gaussian the target is drawn as). Of two peaks
closer than `nms_radius_frac` x the larger radius, the weaker is dropped (size-aware suppression: a large
crater's broad peak must not hide a small crater on its rim, nor leave duplicates on its floor).

A large crater's heatmap peak is broad (drawn with sigma = r/5), so its centre is the least precise; its rim
is hundreds of pixels of the rim map. With `rim_refine_min_px`, each peak at least that large is moved to
the centre of a robust ellipse fit to the rim pixels along its circle (`trn.detect.extract.ring_fit_at`, as
the masks head's rim-only craters), kept only when the fit agrees with the peak (nearly round, about the
peak's radius and place); otherwise the peak stands."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd

from trn.detect.extract import COLUMNS, ring_fit_at


def _parabola_offset(lm: np.ndarray, l0: np.ndarray, lp: np.ndarray) -> np.ndarray:
    den = lm - 2.0 * l0 + lp
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(den < -1e-9, 0.5 * (lm - lp) / den, 0.0)
    return np.clip(off, -0.5, 0.5)


def extract_peaks(heat: np.ndarray, log_radius: np.ndarray, center_threshold: float = 0.3,
                  min_radius_px: float = 2.0, nms_radius_frac: float = 0.6, drop_border: bool = False,
                  max_detections: int = 2000, rim: np.ndarray | None = None, rim_refine_min_px: float | None = None,
                  rim_threshold: float = 0.5, rim_refine_axes: bool = True) -> pd.DataFrame:  # fmt: skip
    """Detections (x, y, a, b, theta_deg, score) from a heatmap in [0, 1] and a log-radius map (H, W).
    Circles: a = b = the radius at the peak, theta 0; score = the peak's heat. With `rim` (the head's rim
    probabilities) and `rim_refine_min_px`, peaks of at least that radius are refined on the rim map
    (`refine_on_rim`; rim_refine_axes: also take the fit's axes and angle, else the centre alone)."""
    H, W = heat.shape
    local_max = heat >= cv2.dilate(heat, np.ones((3, 3), np.uint8))
    iy, ix = np.nonzero(local_max & (heat >= center_threshold))
    if len(ix) > max_detections:
        keep = np.argsort(-heat[iy, ix])[:max_detections]
        iy, ix = iy[keep], ix[keep]
    if not len(ix):
        return pd.DataFrame(columns=COLUMNS)
    logh = np.log(np.clip(heat, 1e-6, None))
    yp, xp = np.clip(iy, 1, H - 2), np.clip(ix, 1, W - 2)
    dx = _parabola_offset(logh[yp, xp - 1], logh[yp, xp], logh[yp, xp + 1])
    dy = _parabola_offset(logh[yp - 1, xp], logh[yp, xp], logh[yp + 1, xp])
    dx = np.where((ix > 0) & (ix < W - 1), dx, 0.0)
    dy = np.where((iy > 0) & (iy < H - 1), dy, 0.0)
    x, y = ix + dx, iy + dy
    r = np.exp(log_radius[iy, ix])
    score = heat[iy, ix]
    ok = r >= min_radius_px
    if drop_border:  # a crater cut by the frame edge
        ok &= (x - r >= 0) & (y - r >= 0) & (x + r <= W - 1) & (y + r <= H - 1)
    x, y, r, score = x[ok], y[ok], r[ok], score[ok]
    order = np.argsort(-score)
    x, y, r, score = x[order], y[order], r[order], score[order]
    kept = np.ones(len(x), bool)
    for i in range(len(x)):
        if not kept[i]:
            continue
        d = np.hypot(x[i + 1 :] - x[i], y[i + 1 :] - y[i])
        close = d < nms_radius_frac * np.maximum(r[i + 1 :], r[i]) * (np.abs(np.log(r[i + 1 :] / r[i])) < 0.5)
        kept[i + 1 :] &= ~close
    out = pd.DataFrame({"x": x[kept], "y": y[kept], "a": r[kept], "b": r[kept], "theta_deg": 0.0,
                        "score": score[kept]})[COLUMNS]  # fmt: skip
    if rim is not None and rim_refine_min_px is not None:
        out = refine_on_rim(out, rim, rim_refine_min_px, rim_threshold, axes=rim_refine_axes)
    return out


def refine_on_rim(det: pd.DataFrame, rim: np.ndarray, min_radius_px: float, rim_threshold: float = 0.5,
                  axis_ratio: float = 0.75, tolerance: float = 0.25, axes: bool = True) -> pd.DataFrame:  # fmt: skip
    """Detections of radius >= min_radius_px moved to the ellipse fitted to the rim pixels (rim >=
    rim_threshold) along their circle, with that ellipse's axes and angle (`axes`; else their own); kept as
    they are unless the fit is nearly round (b/a >= axis_ratio) and within `tolerance` x the radius (+1 px) of
    the peak's centre and radius."""
    big = np.flatnonzero(det["a"].to_numpy(float) >= min_radius_px)
    if not len(big):
        return det
    ys, xs = np.nonzero(rim >= rim_threshold)
    out = det.to_dict("list")
    for i in big:
        x, y, r = out["x"][i], out["y"][i], out["a"][i]
        fit = ring_fit_at(xs, ys, x, y, r)
        if fit is None:
            continue
        cx, cy, a, b, theta = fit
        limit = tolerance * r + 1.0
        if b / a < axis_ratio or abs(a - r) > limit or np.hypot(cx - x, cy - y) > limit:
            continue
        out["x"][i], out["y"][i] = cx, cy
        if axes:
            out["a"][i], out["b"][i], out["theta_deg"][i] = a, b, theta
    return pd.DataFrame(out)[COLUMNS]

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
peak's radius and place); otherwise the peak stands. That fit reads only rim pixels above a threshold, and a
large crater's rim probabilities are mostly low (a shadow-cut, degraded rim), so `rim_refine="circle"`
instead searches for the circle along which the rim *probabilities* are highest (`circle_on_rim`: a
template match, every pixel's probability counted, no threshold).

A net trained with the centre-offset outputs (`model.center_offset`) regresses, at every pixel of a crater's
heat peak, the offset to its centre; each peak's centre is then the heat-weighted vote of its 3 x 3
neighbourhood (`offset_vote`, which replaces the parabola), before any rim refinement."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np
import pandas as pd

from trn.detect.extract import COLUMNS, ring_fit_at

#: the ways `extract_peaks` can refine a large peak on the rim map
RIM_REFINES = ("ellipse", "circle")


def _parabola_offset(lm: np.ndarray, l0: np.ndarray, lp: np.ndarray) -> np.ndarray:
    den = lm - 2.0 * l0 + lp
    with np.errstate(divide="ignore", invalid="ignore"):
        off = np.where(den < -1e-9, 0.5 * (lm - lp) / den, 0.0)
    return np.clip(off, -0.5, 0.5)


def extract_peaks(heat: np.ndarray, log_radius: np.ndarray, center_threshold: float = 0.3,
                  min_radius_px: float = 2.0, nms_radius_frac: float = 0.6, drop_border: bool = False,
                  max_detections: int = 2000, rim: np.ndarray | None = None, rim_refine_min_px: float | None = None,
                  rim_threshold: float = 0.5, rim_refine_axes: bool = True,
                  rim_refine: str = "ellipse", rim_blend_px: float | None = None, rim_grid_px: float | None = None,
                  offset: np.ndarray | None = None, center_offset: bool | None = None,
                  verify: Callable | None = None) -> pd.DataFrame:  # fmt: skip
    """Detections (x, y, a, b, theta_deg, score) from a heatmap in [0, 1] and a log-radius map (H, W).
    Circles: a = b = the radius at the peak, theta 0; score = the peak's heat. With `offset` (2, H, W: the
    head's predicted pixel-to-centre dx, dy) the centre is `offset_vote`'s, unless center_offset is false
    (None: use the offset when there is one; true without one is an error). With `rim` (the head's rim
    probabilities) and `rim_refine_min_px`, peaks of at least that radius are refined on the rim map
    (rim_refine: "ellipse" -- `refine_on_rim`, rim_refine_axes: also take the fit's axes and angle, else the
    centre alone -- or "circle" -- `circle_on_rim`, the centre alone, blended with the peak's by
    rim_blend_px, its first grid no finer than rim_grid_px: `circle_fit_on_rim`'s grid_px). With `verify` (a
    callable (detections, heat, log_radius, rim) -> which to keep, e.g. `trn.detect.verify.CandidateVerifier.keep`),
    the peaks left by the suppression are kept or dropped by it before any rim refinement (so only kept ones pay
    for it)."""
    if rim_refine not in RIM_REFINES:
        raise ValueError(f"detector.extraction.rim_refine={rim_refine!r}: expected one of {RIM_REFINES}")
    if rim_blend_px is not None and rim_refine != "circle":
        raise ValueError(f"detector.extraction.rim_blend_px={rim_blend_px}: applies to rim_refine=circle only")
    if rim_grid_px is not None and rim_refine != "circle":
        raise ValueError(f"detector.extraction.rim_grid_px={rim_grid_px}: applies to rim_refine=circle only")
    if rim_grid_px is not None and not 0.0 < rim_grid_px <= 2.0:
        raise ValueError(f"detector.extraction.rim_grid_px={rim_grid_px}: expected a spacing in (0, 2] px (a ring "
                         "of rim probability is 2-3 px wide) or null")  # fmt: skip
    if center_offset and offset is None:
        raise ValueError("detector.extraction.center_offset=true: this detector has no centre-offset outputs "
                         "(a net trained with model.center_offset=true has)")  # fmt: skip
    H, W = heat.shape
    local_max = heat >= cv2.dilate(heat, np.ones((3, 3), np.uint8))
    iy, ix = np.nonzero(local_max & (heat >= center_threshold))
    if len(ix) > max_detections:
        keep = np.argsort(-heat[iy, ix])[:max_detections]
        iy, ix = iy[keep], ix[keep]
    if not len(ix):
        return pd.DataFrame(columns=COLUMNS)
    if offset is not None and center_offset is not False:
        x, y = offset_vote(heat, offset, ix, iy)
    else:
        x, y = parabola_centres(heat, ix, iy)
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
    if verify is not None and len(out):
        out = out[np.asarray(verify(out, heat, log_radius, rim), bool)].reset_index(drop=True)
    if rim is not None and rim_refine_min_px is not None:
        if rim_refine == "circle":
            out = circle_on_rim(out, rim, rim_refine_min_px, blend_px=rim_blend_px, grid_px=rim_grid_px)
        else:
            out = refine_on_rim(out, rim, rim_refine_min_px, rim_threshold, axes=rim_refine_axes)
    return out


def parabola_centres(heat: np.ndarray, ix: np.ndarray, iy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Sub-pixel centres of the peaks at integer pixels (ix, iy): a parabola through the log-heat of each peak
    and its two neighbours per axis (none at the image's edge)."""
    H, W = heat.shape
    yp, xp = np.clip(iy, 1, H - 2), np.clip(ix, 1, W - 2)

    def logh(yy: np.ndarray, xx: np.ndarray) -> np.ndarray:  # the log of the 5 pixels per peak, not of the map
        return np.log(np.clip(heat[yy, xx], 1e-6, None))

    dx = _parabola_offset(logh(yp, xp - 1), logh(yp, xp), logh(yp, xp + 1))
    dy = _parabola_offset(logh(yp - 1, xp), logh(yp, xp), logh(yp + 1, xp))
    dx = np.where((ix > 0) & (ix < W - 1), dx, 0.0)
    dy = np.where((iy > 0) & (iy < H - 1), dy, 0.0)
    return ix + dx, iy + dy


def offset_vote(heat: np.ndarray, offset: np.ndarray, ix: np.ndarray, iy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres of the peaks at integer pixels (ix, iy): each pixel q of the 3 x 3 around a peak votes for
    q + offset(q), weighted by its heat (the head regresses the offset over the whole peak, so a broad peak's
    neighbours carry as much of the centre as its maximum)."""
    H, W = heat.shape
    num_x, num_y, den = np.zeros(len(ix)), np.zeros(len(ix)), np.zeros(len(ix))
    for oy in (-1, 0, 1):
        for ox in (-1, 0, 1):
            qx, qy = np.clip(ix + ox, 0, W - 1), np.clip(iy + oy, 0, H - 1)
            h = heat[qy, qx].astype(float)
            num_x += h * (qx + offset[0, qy, qx])
            num_y += h * (qy + offset[1, qy, qx])
            den += h
    den = np.maximum(den, 1e-12)
    return num_x / den, num_y / den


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


def _mean_rim_along(rim: np.ndarray, cx: np.ndarray, cy: np.ndarray, R: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """Mean rim probability (bilinear) along each circle (cx, cy, R), over its points inside the image; -1
    where less than half of the circle is inside. (Not `trn.detect.extract.circle_support`, the fraction of
    one circle above a threshold: here every probability counts, for many circles at once.)
    cv2.remap samples them: ~6x faster than scipy's map_coordinates, which made the refinement most of a
    frame's detection time; its bilinear weights are quantised to 1/32 px, below the search's finest step.
    The points are computed in float32 (what remap takes: float64 then a cast cost 4x the sampling), and
    circles wholly inside the image -- nearly all -- skip the per-point inside mask."""
    cx, cy, R = (np.asarray(v, np.float32)[:, None] for v in (cx, cy, R))
    xs = R * np.cos(angles).astype(np.float32)
    xs += cx  # in place: one (circles, angles) array a coordinate, not two
    ys = R * np.sin(angles).astype(np.float32)
    ys += cy
    H, W = rim.shape
    v = cv2.remap(rim, xs, ys, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    if ((cx - R >= 0) & (cx + R <= W - 1) & (cy - R >= 0) & (cy + R <= H - 1)).all():
        return v.mean(axis=1)
    inside = (xs >= 0) & (xs <= W - 1) & (ys >= 0) & (ys <= H - 1)
    mean = np.where(inside, v, 0.0).sum(axis=1) / np.maximum(inside.sum(axis=1), 1)
    return np.where(inside.mean(axis=1) >= 0.5, mean, -1.0)


#: the refinement grids' 5 x 5 x 5 offsets in units of their spacing (x, y, radius), drawn once
_GRID5 = tuple(g.ravel() for g in np.meshgrid(*[np.arange(-2.0, 2.0 + 1e-9)] * 3, indexing="ij"))


def circle_fit_on_rim(rim: np.ndarray, x: float, y: float, r: float, search: float = 0.35,
                      radii: tuple[float, float] = (0.7, 1.3), n_angles: int = 64,
                      grid_px: float | None = None) -> tuple[float, ...]:  # fmt: skip
    """The circle (cx, cy, R) within `search` x r of (x, y) and radii x r along which the mean rim probability
    is highest, and that mean: a grid of spacing max(0.5, r/15) px -- or, with grid_px, of at least grid_px --
    then three 5 x 5 x 5 grids around the best so far, each a quarter as fine as the one before (from half the
    first grid's spacing: +-1 of its spacings, then +-1/4, +-1/16) -- a sixth of the circles two 9 x 9 x 9
    grids took, which were over half of the search's. The first grid is 11 x 11 x 10 circles at r/15; at a
    spacing of 1 px (grid_px=1) a peak of 8 px has 6 x 6 x 5, one of 12 px 9 x 9 x 8, and from 15 px it is
    r/15 again: the search is cheaper where most peaks are. Not coarser: a first grid of 2 r/15 at every
    radius (tried in session 35) lost large craters on the band (recall at >= 80 px across 0.48 -> 0.43)."""
    angles = np.linspace(0.0, 2.0 * np.pi, n_angles, endpoint=False)
    rim = np.ascontiguousarray(rim, np.float32)  # cv2.remap's input
    step = max(0.5, r / 15.0)
    first = step if grid_px is None else max(step, float(grid_px))
    offsets = np.arange(-search * r, search * r + 1e-9, first)
    sizes = np.arange(radii[0] * r, radii[1] * r + 1e-9, first)

    def best_of(cx: np.ndarray, cy: np.ndarray, R: np.ndarray) -> tuple[float, float, float, float]:
        support = _mean_rim_along(rim, cx, cy, R, angles)
        k = int(np.argmax(support))
        return float(cx[k]), float(cy[k]), float(R[k]), float(support[k])

    dx, dy, R = (g.ravel() for g in np.meshgrid(offsets, offsets, sizes, indexing="ij"))
    best = best_of(x + dx, y + dy, R)
    for scale in (0.5, 0.125, 0.03125):  # a quarter as fine each time, around the best so far
        dx, dy, dr = (g * scale * first for g in _GRID5)
        best = best_of(best[0] + dx, best[1] + dy, np.maximum(best[2] + dr, 1.0))
    return best


def circle_on_rim(det: pd.DataFrame, rim: np.ndarray, min_radius_px: float, max_shift: float = 0.25,
                  blend_px: float | None = None, grid_px: float | None = None) -> pd.DataFrame:  # fmt: skip
    """Detections of radius >= min_radius_px moved to the centre of `circle_fit_on_rim`'s circle, unless it lies
    more than `max_shift` x the radius from the peak (another crater's rim) or no circle is in the image.
    With `blend_px`, to the mean of the circle's centre and the peak's weighted w = r^2 / (r^2 + blend_px^2)
    and 1 - w: the peak's error grows with the radius (its heat is drawn with sigma r/5), the circle's does not,
    so at radius blend_px the two count alike and the largest craters take the circle's alone.

    How the defaults of `detector=cnn_real` were chosen, and what they do to its scores:
    experiments/eval_detector_real/README.md."""
    big = np.flatnonzero(det["a"].to_numpy(float) >= min_radius_px)
    if not len(big):
        return det
    rim = np.ascontiguousarray(rim, np.float32)  # once, not per circle search
    out = det.to_dict("list")
    for i in big:
        x, y, r = out["x"][i], out["y"][i], out["a"][i]
        cx, cy, _, support = circle_fit_on_rim(rim, x, y, r, grid_px=grid_px)
        if support < 0 or np.hypot(cx - x, cy - y) > max_shift * r:
            continue
        w = 1.0 if blend_px is None else r * r / (r * r + float(blend_px) ** 2)
        out["x"][i], out["y"][i] = w * cx + (1.0 - w) * x, w * cy + (1.0 - w) * y
    return pd.DataFrame(out)[COLUMNS]

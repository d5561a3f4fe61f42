"""The detector's errors along a track: how far each true crater's detection is from its true projection,
frame after frame, and how long that error stays the same.

Consecutive navigation frames share most of their craters and the same illumination, so a crater's pixel
error is not white: the filter's R (white) is then overconfident. These functions measure what the filter
needs to know -- a robust sigma over all matches in a wide gate (not the tails cut by a 2 px gate), the
fraction beyond 2 px, and the error's autocorrelation with its AR(1) correlation time.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

#: Normal-consistent scale of the median absolute deviation (sigma = 1.4826 MAD for a Gaussian).
MAD_TO_SIGMA = 1.4826


def error_tracks(detections: list[dict], truth: list[dict], gate_px: float = 5.0) -> pd.DataFrame:
    """One row per (frame, true crater) whose nearest detection lies within `gate_px`: frame, crater (the
    catalog row), ex, ey (detection minus truth, px), and the crater's apparent radius a (px)."""
    cols = ["frame", "crater", "ex", "ey", "a"]
    parts = {c: [] for c in cols}  # arrays per frame, one table at the end (not a DataFrame per frame)
    for k, (det, tru) in enumerate(zip(detections, truth, strict=True)):
        if not len(det["x"]) or not len(tru["x"]):
            continue
        d = np.hypot(det["x"][None] - tru["x"][:, None], det["y"][None] - tru["y"][:, None])
        j = d.argmin(axis=1)
        ok = d[np.arange(len(j)), j] <= gate_px
        if ok.any():
            parts["frame"].append(np.full(int(ok.sum()), k, np.int64))
            parts["crater"].append(np.asarray(tru["catalog_row"])[ok])
            parts["ex"].append(det["x"][j[ok]] - tru["x"][ok])
            parts["ey"].append(det["y"][j[ok]] - tru["y"][ok])
            parts["a"].append(np.asarray(tru["a"])[ok])
    if not parts["frame"]:
        return pd.DataFrame(columns=cols)
    return pd.DataFrame({c: np.concatenate(v) for c, v in parts.items()})


def fix_tracks(detections: list[dict], truth: list[dict], matcher) -> pd.DataFrame:
    """As `error_tracks`, for the pairs `matcher` makes at frame k between the detections and the true
    craters' projections (what the filter's prediction is when its state is right): frame, crater (the
    catalog row the fix is taken for), ex, ey (detection minus that crater's true position), a. A wrong pair is
    kept as the filter would take it (its error is the distance to the other crater)."""
    cols = ["frame", "crater", "ex", "ey", "a"]
    parts = {c: [] for c in cols}
    for k, (det, tru) in enumerate(zip(detections, truth, strict=True)):
        if not len(det["x"]) or not len(tru["x"]):
            continue
        m = matcher.match(det, tru, k)
        if not len(m):
            continue
        parts["frame"].append(np.full(len(m), k, np.int64))
        parts["crater"].append(np.asarray(tru["catalog_row"])[m.cat])
        parts["ex"].append(np.asarray(det["x"], float)[m.det] - np.asarray(tru["x"], float)[m.cat])
        parts["ey"].append(np.asarray(det["y"], float)[m.det] - np.asarray(tru["y"], float)[m.cat])
        parts["a"].append(np.asarray(tru["a"], float)[m.cat])
    if not parts["frame"]:
        return pd.DataFrame(columns=cols)
    return pd.DataFrame({c: np.concatenate(v) for c, v in parts.items()})


def robust_sigma(e: np.ndarray) -> float:
    """Per-axis sigma from the median absolute deviation (insensitive to the outliers a wide gate keeps)."""
    e = np.asarray(e, dtype=float)
    e = e[np.isfinite(e)]
    return float(MAD_TO_SIGMA * np.median(np.abs(e - np.median(e)))) if len(e) else float("nan")


def autocorrelation(tracks: pd.DataFrame, max_lag: int = 60, track_key: str | tuple = "crater") -> pd.DataFrame:
    """Pooled autocorrelation of the per-axis error at lags 0..max_lag frames: over every track (a crater
    seen in consecutive frames; `track_key` the columns that name one), the sum of e_k e_{k+lag} over the
    pairs present at both frames, normalised by the pairs' energies. The error is not de-meaned per
    crater: a crater's constant bias is exactly the correlated part the filter must know about."""
    keys = [track_key] if isinstance(track_key, str) else list(track_key)
    if not len(tracks):
        return _autocorrelation_merge(tracks, max_lag, keys)
    # Each (track, frame) as one integer code, sorted: the row `lag` frames later in the same track is found by
    # a binary search for code + lag (the span leaves room for the largest lag, so no search reaches the next
    # track). The same pairs as joining the table with itself on (track, frame + lag), without 61 joins of
    # ~10^6 rows (a few seconds of mc_5km's set-up).
    track = tracks.groupby(keys, sort=False).ngroup().to_numpy(np.int64)
    frame = tracks["frame"].to_numpy(np.int64)
    span = int(frame.max() - frame.min()) + int(max_lag) + 1
    code = track * span + (frame - frame.min())
    order = np.argsort(code, kind="stable")
    code = code[order]
    if np.any(code[1:] == code[:-1]):  # a track seen twice in a frame: the join's cross products
        return _autocorrelation_merge(tracks, max_lag, keys)
    ex, ey = tracks["ex"].to_numpy(float)[order], tracks["ey"].to_numpy(float)[order]
    out = []
    for lag in range(int(max_lag) + 1):
        j = np.searchsorted(code, code + lag)
        i = np.flatnonzero(j < len(code))
        i = i[code[j[i]] == code[i] + lag]
        if not len(i):
            out.append((lag, np.nan, 0))
            continue
        a, b = np.concatenate([ex[i], ey[i]]), np.concatenate([ex[j[i]], ey[j[i]]])
        out.append((lag, float((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum())), len(i)))
    return pd.DataFrame(out, columns=["lag", "rho", "pairs"])


def _autocorrelation_merge(tracks: pd.DataFrame, max_lag: int, keys: list) -> pd.DataFrame:
    """`autocorrelation` by joining the table with itself at each lag (any table, duplicates included)."""
    t = tracks.sort_values([*keys, "frame"])
    out = []
    for lag in range(int(max_lag) + 1):
        later = t.assign(frame=t["frame"] - lag)
        pairs = t.merge(later, on=[*keys, "frame"], suffixes=("", "_lag"))
        if not len(pairs):
            out.append((lag, np.nan, 0))
            continue
        a = np.concatenate([pairs["ex"], pairs["ey"]])
        b = np.concatenate([pairs["ex_lag"], pairs["ey_lag"]])
        out.append((lag, float((a * b).sum() / np.sqrt((a * a).sum() * (b * b).sum())), len(pairs)))
    return pd.DataFrame(out, columns=["lag", "rho", "pairs"])


def correlation_time(acf: pd.DataFrame, dt: float = 1.0, min_pairs: int = 50) -> float:
    """The AR(1) correlation time tau (s) that fits the autocorrelation, rho(lag) = exp(-lag dt / tau):
    least squares on log rho over the lags with enough pairs while rho stays above 0.05 (the noise floor).
    inf when the error does not decorrelate over the lags measured; 0 when it is white."""
    a = acf[(acf["lag"] > 0) & (acf["pairs"] >= min_pairs)]
    a = a[a["rho"].notna()]
    if not len(a):
        return float("nan")
    if a["rho"].iloc[0] <= 0.05:
        return 0.0
    below = np.flatnonzero(a["rho"].to_numpy() <= 0.05)
    a = a.iloc[: below[0]] if len(below) else a
    lag, rho = a["lag"].to_numpy(float), a["rho"].to_numpy(float)
    slope = float((lag * np.log(rho)).sum() / (lag * lag).sum())  # through the origin: rho(0) = 1
    return float("inf") if slope >= 0 else float(-dt / slope)


def drift_fit(
    tracks: pd.DataFrame, dt: float = 1.0, gate_px: float = 2.0, min_frames: int = 20, keys=("realization", "crater")
) -> dict[str, float]:
    """Bias + drift + white: each crater's error along its track fitted per axis as e = b + d (t - t_0) + w
    (least squares over the tracks of at least `min_frames` frames, matches within `gate_px`: the gate's
    outliers are the matcher's business, not R's). Returns the per-axis sigma of the bias at the track's first
    frame (its value when the filter first sees the crater), of the drift d (px/s), and of the white rest w --
    the last inflated by its own short memory (1 + 2 sum of its autocorrelation over the first lags, to its
    first zero), the variance of the drift and bias estimates corrected for what w alone puts into them; and
    the drifts' mean per axis; and the sigma of a drift every crater of a truth shares (`drift_common_sigma_pxps`:
    the rms over truths of each truth's mean drift, both axes, less what the craters' own drifts and the white
    rest put into a mean of that many tracks; zero with fewer than two truths), which the craters' own drift
    sigma then leaves out."""
    keys = [k for k in keys if k in tracks]
    t = tracks[np.hypot(tracks["ex"], tracks["ey"]) <= gate_px]
    t = t[t.groupby(keys)["frame"].transform("size") >= min_frames].sort_values([*keys, "frame"])
    if not len(t):
        return {"drift_tracks": 0.0}
    g = t.groupby(keys)["frame"]
    tc = (t["frame"] - g.transform("mean")).to_numpy(float) * dt
    t0 = (g.transform("min") - g.transform("mean")).to_numpy(float) * dt
    groups = t.groupby(keys).ngroup().to_numpy()
    S = np.bincount(groups, tc * tc)
    n = np.bincount(groups).astype(float)
    first = np.bincount(groups, t0) / n  # each track's first frame, from its centre (s)
    d_all, b_all, res = [], [], {}
    for ax in ("ex", "ey"):
        e = t[ax].to_numpy(float)
        mean = np.bincount(groups, e) / n
        d = np.bincount(groups, tc * (e - mean[groups])) / S
        res[ax] = e - mean[groups] - d[groups] * tc
        d_all.append(d)
        b_all.append(mean + d * first)  # the fit at each track's first frame
    rest = t[[*keys, "frame"]].assign(ex=res["ex"], ey=res["ey"])
    acf = autocorrelation(rest, max_lag=10, track_key=tuple(keys))
    r = acf["rho"].to_numpy()[1:]
    stop = np.flatnonzero(~(r > 0))
    memory = float(1.0 + 2.0 * r[: stop[0] if len(stop) else len(r)].sum())
    white2 = float(np.mean(np.concatenate([res["ex"], res["ey"]]) ** 2)) * n.mean() / max(n.mean() - 2.0, 1.0)
    d, b = np.concatenate(d_all), np.concatenate(b_all)
    S2, n2, t02 = np.tile(S, 2), np.tile(n, 2), np.tile(first, 2)
    drift2 = max(float(d.var() - np.mean(white2 * memory / S2)), 0.0)
    common2 = 0.0
    if "realization" in keys and t["realization"].nunique() > 1:
        truth = t.groupby(keys)["realization"].first().to_numpy()
        per_truth = [(dd[truth == r].mean(), len(dd[truth == r])) for dd in d_all for r in np.unique(truth)]
        means, counts = np.array(per_truth).T
        common2 = max(float(np.mean(means**2) - np.mean((drift2 + np.mean(white2 * memory / S)) / counts)), 0.0)
        drift2 = max(drift2 - common2, 0.0)  # a crater's own drift: the shared part is the common state's
    bias2 = max(float(b.var() - np.mean(white2 * memory * (1.0 / n2 + t02**2 / S2))), 0.0)
    return {"drift_bias_sigma_px": float(np.sqrt(bias2)), "drift_sigma_pxps": float(np.sqrt(drift2)),
            "drift_white_sigma_px": float(np.sqrt(white2 * memory)), "drift_white_memory": memory,
            "drift_mean_x_pxps": float(d_all[0].mean()), "drift_mean_y_pxps": float(d_all[1].mean()),
            "drift_common_sigma_pxps": float(np.sqrt(common2)),
            "drift_tracks": float(len(n)), "drift_gate_px": float(gate_px)}  # fmt: skip


def common_mode_fit(
    tracks: pd.DataFrame,
    dt: float = 1.0,
    gate_px: float = 2.0,
    lags=(0, 1, 2, 5, 10, 20, 30, 40, 60, 80, 120, 160, 200, 240),
    keys=("realization",),
) -> dict[str, float]:
    """The error common to every crater of a frame (the same sun and terrain move every centre alike): the
    covariance between *different* craters' errors, in the same frame (lag 0) and `lag` frames apart -- a
    crater's own bias never pairs with itself here, so only what craters share remains. Per truth and axis:
    (sum of errors at k)(sum at k + lag) minus the same-crater products, over the number of different-crater
    pairs. Fitted as C(lag) = offset^2 + sigma^2 exp(-lag dt / tau): a constant offset (not de-meaned: the
    filter starts it at zero) and a first-order Gauss-Markov part (tau on a grid, offset^2 and sigma^2 >= 0
    by least squares). Returns both sigmas (px), tau (s) and the covariances measured, pooled over the two
    image axes (`common_offset_px`, ...) and per axis (`common_offset_x_px`, ..., `common_time_y_s`): the
    sun's direction is fixed in the image, so the shading shift need not be the same along and across it."""
    keys = [k for k in keys if k in tracks]
    t = tracks[np.hypot(tracks["ex"], tracks["ey"]) <= gate_px]
    per_frame = t.groupby([*keys, "frame"]).agg(sx=("ex", "sum"), sy=("ey", "sum"), n=("ex", "size")).reset_index()
    crater_keys = [*keys, "crater"]
    cov = []  # (lag, covariance in x, in y)
    for lag in lags:
        f = per_frame.merge(per_frame.assign(frame=per_frame["frame"] - lag), on=[*keys, "frame"], suffixes=("", "_l"))
        same = t.merge(t.assign(frame=t["frame"] - lag), on=[*crater_keys, "frame"], suffixes=("", "_l"))
        pairs = float((f["n"] * f["n_l"]).sum()) - len(same)
        if pairs > 0:
            cx = float((f["sx"] * f["sx_l"]).sum() - (same["ex"] * same["ex_l"]).sum()) / pairs
            cy = float((f["sy"] * f["sy_l"]).sum() - (same["ey"] * same["ey_l"]).sum()) / pairs
            cov.append((lag, cx, cy))
    out = {f"common_cov_lag{lag}": 0.5 * (cx + cy) for lag, cx, cy in cov}
    if len(cov) < 3:
        names = (("offset", "px"), ("sigma", "px"), ("time", "s"))
        return {**{f"common_{q}{a}_{u}": 0.0 for q, u in names for a in ("", "_x", "_y")}, **out}
    lag, cx, cy = (np.array(v, dtype=float) for v in zip(*cov, strict=True))
    fits = {"": offset_gauss_markov_fit(lag, 0.5 * (cx + cy), dt), "_x": offset_gauss_markov_fit(lag, cx, dt),
            "_y": offset_gauss_markov_fit(lag, cy, dt)}  # fmt: skip
    for axis, (offset, sigma, tau) in fits.items():
        out.update({f"common_offset{axis}_px": offset, f"common_sigma{axis}_px": sigma, f"common_time{axis}_s": tau})
    return out


def offset_gauss_markov_fit(lag: np.ndarray, c: np.ndarray, dt: float = 1.0) -> tuple[float, float, float]:
    """(offset, sigma, tau) of C(lag) = offset^2 + sigma^2 exp(-lag dt / tau) fitted to covariances c: tau on a
    grid of 2-2000 s, offset^2 and sigma^2 >= 0 by least squares at each."""
    best = None
    for tau in np.geomspace(2.0, 2000.0, 61):
        A = np.stack([np.ones_like(lag), np.exp(-lag * dt / tau)], axis=1)
        coef = np.clip(np.linalg.lstsq(A, c, rcond=None)[0], 0.0, None)
        err = float(np.sum((A @ coef - c) ** 2))
        if best is None or err < best[0]:
            best = (err, tau, coef)
    _, tau, (offset2, sigma2) = best
    return float(np.sqrt(offset2)), float(np.sqrt(sigma2)), float(tau)


def error_statistics(tracks: pd.DataFrame, acf: pd.DataFrame, dt: float = 1.0) -> dict[str, float]:
    """What sigma.json and the Monte Carlo report about the detector's errors along the track."""
    e = np.concatenate([tracks["ex"].to_numpy(float), tracks["ey"].to_numpy(float)])
    radial = np.hypot(tracks["ex"].to_numpy(float), tracks["ey"].to_numpy(float))
    return {
        "error_sigma_robust_px": robust_sigma(e),
        "error_sigma_std_px": float(np.std(e)) if len(e) else float("nan"),
        "error_beyond_2px_fraction": float((radial > 2.0).mean()) if len(radial) else float("nan"),
        "error_correlation_time_s": correlation_time(acf, dt),
        "error_lag1_correlation": float(acf.loc[acf["lag"] == 1, "rho"].iloc[0]) if (acf["lag"] == 1).any() else np.nan,
        "error_matches": float(len(tracks)),
        "error_track_frames_median": track_frames(tracks),
    }


def track_frames(tracks: pd.DataFrame, keys=("realization", "crater")) -> float:
    """Median number of frames a true crater is tracked (found within the gate): the most frames its error
    can be correlated over."""
    keys = [k for k in keys if k in tracks]
    return float(tracks.groupby(keys).size().median()) if len(tracks) else float("nan")


def along_sources(sources: list, dt: float, gate_px: float = 5.0, max_lag: int = 60, min_diameter_px: float = 0.0,
                  fit_gate_px: float = 2.0, matcher=None) -> tuple[dict, pd.DataFrame]:  # fmt: skip
    """The detector's error statistics over every truth's frames (prepared `CnnSource`s: their detections
    and true craters per frame), tracks keyed by (truth, crater). Only true craters of an apparent diameter
    >= `min_diameter_px` count: the filter predicts no smaller, and the small ones the detector finds have
    smaller errors (mc_1km_500_guarded: 0.23-0.28 px per axis under 8 px, 0.28-0.69 px from 8 px up, rising with
    size), which would set its noise too low. With a `matcher`, only the fixes it takes at the true state
    (`fix_tracks`): the measurements the filter is given, where every detected crater would describe others
    (the quadrant spread takes the four nearest its anchors, away from the edges). The bias + drift and
    common-offset fits take the matches within `fit_gate_px`. Returns (statistics, autocorrelation)."""
    tracks = []
    for j, s in enumerate(sources):
        truth = _at_least(s.truth, min_diameter_px)
        t = fix_tracks(s.frames, truth, matcher) if matcher is not None else error_tracks(s.frames, truth, gate_px)
        tracks.append(t.assign(realization=j))
    table = pd.concat(tracks, ignore_index=True)
    acf = autocorrelation(table, max_lag, track_key=("realization", "crater"))
    stats = {
        **error_statistics(table, acf, dt),
        "error_gate_px": float(gate_px),
        "error_min_diameter_px": float(min_diameter_px),
        "error_fixes_only": float(matcher is not None),
        **drift_fit(table, dt, gate_px=fit_gate_px),
        **common_mode_fit(table, dt, gate_px=fit_gate_px),
    }
    return stats, acf


def _at_least(truth: list[dict], min_diameter_px: float) -> list[dict]:
    """The true craters of each frame with an apparent diameter 2a >= min_diameter_px."""
    if not min_diameter_px:
        return truth
    return [{c: np.asarray(v)[2 * np.asarray(t["a"]) >= min_diameter_px] for c, v in t.items()} for t in truth]

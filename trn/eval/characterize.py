"""Global sensor characterization (the paper's Section IV-C): the detector's image-plane error over
images spread uniformly over the sphere, which becomes the filter's measurement noise.

The work is cut into fixed chunks of images. Each chunk's result -- one row per true crater (hit, dx,
dy, size) and one per image (detections, false alarms) -- is saved as soon as it is done, in a folder
named by the hash of everything that decides it. Shard i of n takes chunks i, i+n, ...; a merge
concatenates all chunks in order, so sharded and single-process runs give identical numbers, and an
interrupted run resumes from the chunks already done.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from trn.atomic import atomic_write
from trn.eval.metrics import crater_table, metrics_from_table

LAT_BANDS_DEG = (-90, -60, -30, 0, 30, 60, 90)
DIAMETER_BINS_PX = (10, 15, 20, 30, 40, 60, 80, np.inf)


def chunks(n_images: int, chunk_size: int) -> list[tuple[int, int]]:
    return [(s, min(s + chunk_size, n_images)) for s in range(0, n_images, chunk_size)]


def shard_chunks(n_chunks: int, shard: int | None, num_shards: int) -> list[int]:
    if num_shards < 1:
        raise ValueError(f"characterize.num_shards={num_shards}: must be >= 1")
    if shard is None:
        return list(range(n_chunks))
    if not 0 <= shard < num_shards:
        raise ValueError(f"characterize.shard={shard}: must be in [0, {num_shards}) for num_shards={num_shards}")
    return list(range(shard, n_chunks, num_shards))


def chunk_paths(folder: Path, k: int) -> tuple[Path, Path]:
    return folder / f"chunk_{k:05d}_craters.parquet", folder / f"chunk_{k:05d}_images.parquet"


def run_chunk(folder: Path, k: int, frames: pd.DataFrame, truth: pd.DataFrame, detect: Callable,
              tau_px: float) -> None:  # fmt: skip
    """Detect on the chunk's frames, score against the truth, write both tables (whole, or not at all)."""
    dets = detect(frames)
    by_frame = dict(zip(frames["frame"].astype(int), dets, strict=True))
    craters, images = crater_table(by_frame, truth[truth["frame"].isin(frames["frame"])], tau_px)
    for df, path in zip((craters, images), chunk_paths(folder, k), strict=True):
        with atomic_write(path) as tmp:
            df.to_parquet(tmp, index=False)


def load_chunks(folder: Path, n_chunks: int) -> tuple[pd.DataFrame, pd.DataFrame] | None:
    """All chunks in order, or None while some are missing."""
    paths = [chunk_paths(folder, k) for k in range(n_chunks)]
    if not all(c.exists() and i.exists() for c, i in paths):
        return None
    craters = pd.concat([pd.read_parquet(c) for c, _ in paths], ignore_index=True)
    images = pd.concat([pd.read_parquet(i) for _, i in paths], ignore_index=True)
    return craters, images


def breakdowns(craters: pd.DataFrame, images: pd.DataFrame, frames: pd.DataFrame,
               min_diameter_px: float) -> dict[str, pd.DataFrame]:  # fmt: skip
    """Recall and residual statistics by latitude band, crater diameter and (when the frames carry it)
    sun elevation."""
    meta = frames.set_index("frame")
    c = craters[craters["diameter_px"] >= min_diameter_px].join(meta[["lat"]], on="frame")
    if "sun_elevation_deg" in meta:
        c = c.join(meta[["sun_elevation_deg"]], on="frame")
    c["radial"] = np.hypot(c["dx"], c["dy"])

    def stats(groups) -> pd.DataFrame:
        g = c.groupby(groups, observed=False)
        return pd.DataFrame({"truth": g.size(), "matches": g["hit"].sum(), "recall": g["hit"].mean(),
                             "radial_mean_px": g["radial"].mean(), "radial_std_px": g["radial"].std(ddof=0),
                             "dx_mean_px": g["dx"].mean(), "dy_mean_px": g["dy"].mean()})  # fmt: skip

    out = {"latitude": stats(pd.cut(c["lat"], LAT_BANDS_DEG, include_lowest=True)),
           "diameter": stats(pd.cut(c["diameter_px"], DIAMETER_BINS_PX, right=False))}  # fmt: skip
    if "sun_elevation_deg" in c:
        out["sun_elevation"] = stats(pd.cut(c["sun_elevation_deg"], (0, 5, 10, 20, 30, 45, 90)))
    return out


def statistics(craters: pd.DataFrame, images: pd.DataFrame, min_diameter_px: float) -> dict[str, float]:
    metrics, _ = metrics_from_table(craters, images, min_diameter_px)
    metrics["images"] = float(len(images))
    return metrics


def error_figure(craters: pd.DataFrame, min_diameter_px: float, title: str):
    """The paper's four panels: detection offset vs truth center (scatter), a close-up hexbin density,
    the radial error histogram and the x / y component histograms."""
    h = craters[(craters["diameter_px"] >= min_diameter_px) & craters["hit"]]
    dx, dy = h["dx"].to_numpy(), h["dy"].to_numpy()
    radial = np.hypot(dx, dy)
    fig, ax = plt.subplots(2, 2, figsize=(11, 9))
    ax[0, 0].scatter(dx, dy, s=1, alpha=0.15, color="C0", rasterized=True)
    ax[0, 0].scatter([0], [0], marker="+", s=120, color="C3", label="truth center")
    lim = max(2.0, float(np.nanmax(np.abs(np.concatenate([dx, dy])))) if len(dx) else 2.0)
    ax[0, 0].set(xlim=(-lim, lim), ylim=(-lim, lim), xlabel="Δx (px)", ylabel="Δy (px)", aspect="equal",
                 title=f"detection offset vs truth center ({len(h):,} matches)")  # fmt: skip
    ax[0, 0].legend(fontsize=8)
    hb = ax[0, 1].hexbin(dx, dy, gridsize=40, extent=(-1.2, 1.2, -1.2, 1.2), cmap="viridis", mincnt=1)
    fig.colorbar(hb, ax=ax[0, 1], label="matches")
    ax[0, 1].set(xlabel="Δx (px)", ylabel="Δy (px)", aspect="equal", title="close-up density")
    ax[1, 0].hist(radial, bins=60, color="C0", alpha=0.8)
    ax[1, 0].axvline(radial.mean() if len(radial) else 0, color="C3", label=f"mean {radial.mean():.4f} px")
    ax[1, 0].set(xlabel="radial error (px)", ylabel="matches", title=f"radial: std {radial.std():.4f} px")
    ax[1, 0].legend(fontsize=8)
    bins = np.linspace(-2, 2, 81)
    ax[1, 1].hist(dx, bins=bins, alpha=0.6, label=f"x: mean {dx.mean():+.4f}, std {dx.std():.4f}")
    ax[1, 1].hist(dy, bins=bins, alpha=0.6, label=f"y: mean {dy.mean():+.4f}, std {dy.std():.4f}")
    ax[1, 1].set(xlabel="component error (px)", ylabel="matches", title="x / y components")
    ax[1, 1].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def held_out(frames: pd.DataFrame, training: pd.DataFrame, footprint_rad: float, chunk: int = 2048) -> np.ndarray:
    """Which `frames` (columns x, y, z: camera positions) show no terrain the detector was trained on:
    every training image's ground footprint lies inside an angle `footprint_rad` of its center direction,
    so an image whose center is more than 2 x footprint_rad from every training center shares no ground
    with any of them. Returns a boolean mask over `frames`."""
    for name, t in (("frames", frames), ("training", training)):
        missing = [c for c in ("x", "y", "z") if c not in t]
        if missing:
            raise KeyError(f"held_out: the {name} table has no column(s) {missing}")
    u = frames[["x", "y", "z"]].to_numpy(float)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = training[["x", "y", "z"]].to_numpy(float)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    cos_clear = np.cos(2.0 * footprint_rad)
    keep = np.ones(len(u), bool)
    for s in range(0, len(w), chunk):  # nearest training center = largest dot product
        keep &= (u @ w[s : s + chunk].T).max(axis=1, initial=-1.0) < cos_clear
    return keep


def gated(craters: pd.DataFrame, images: pd.DataFrame, tau_px: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The tables of a wide-gate match (`characterize.wide_tau_px`) cut to a tight gate `tau_px`: a hit
    farther than tau is a miss, and its detection a false alarm of its image. The nearest-neighbour match
    within the tight gate is the same pairing, so this equals matching at tau."""
    far = craters["hit"] & (np.hypot(craters["dx"], craters["dy"]) > tau_px)
    c = craters.copy()
    c.loc[far, "hit"] = False
    c.loc[far, ["dx", "dy"]] = np.nan
    extra = craters[far].groupby("frame").size()
    i = images.copy()
    i["false_alarms"] = i["false_alarms"] + i["frame"].map(extra).fillna(0).astype(int)
    if "off_centre" in i:  # those of them inside half their crater's radius: off-centre, as crater_table counts
        near = far & (np.hypot(craters["dx"], craters["dy"]) <= 0.25 * craters["diameter_px"])
        i["off_centre"] = i["off_centre"] + i["frame"].map(craters[near].groupby("frame").size()).fillna(0).astype(int)
    return c, i


def ungated_statistics(craters: pd.DataFrame, min_diameter_px: float, tau_px: float) -> dict[str, float]:
    """Residuals of every match in the wide gate (craters >= min size): the robust per-axis sigma (MAD, the
    tails kept out of the estimate but not out of the count), the plain per-axis RMS, the fraction beyond
    tau_px (what the tight gate cuts)."""
    from trn.eval.correlation import robust_sigma

    hits = craters[craters["hit"] & (craters["diameter_px"] >= min_diameter_px)]
    e = np.concatenate([hits["dx"].to_numpy(float), hits["dy"].to_numpy(float)])
    radial = np.hypot(hits["dx"], hits["dy"]).to_numpy(float)
    nan = float("nan")
    return {"ungated_matches": float(len(hits)), "sigma_robust_px": robust_sigma(e),
            "sigma_ungated_px": float(np.sqrt(np.mean(e**2))) if len(e) else nan,
            "beyond_tau_fraction": float((radial > tau_px).mean()) if len(radial) else nan}  # fmt: skip

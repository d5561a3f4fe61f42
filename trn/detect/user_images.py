"""The detector on images trn did not render: read any 8/16-bit grey or RGB PNG / JPEG / TIFF / GeoTIFF,
bring it to the detector's training scale, tile it with overlap, detect, merge tiles, and map detections
back to the input's own pixels.

Pixel convention (as everywhere in trn): pixel (i, j) has its center at (u, v) = (i, j). Resampling by a
factor s maps u -> (u + 0.5) s - 0.5.
"""

from __future__ import annotations

import glob
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from trn.data.maps import normalize_percentile

SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff")


class ImageReadError(ValueError):
    """An input that cannot be used; the message names the file."""


@dataclass
class UserImage:
    path: Path
    pixels: np.ndarray  # (H, W) float32 grey
    gsd_m: float | None  # metres per pixel, from a GeoTIFF transform when it has a projected CRS


def list_inputs(spec: str | Path) -> list[Path]:
    """An image file, a folder (its images, sorted) or a glob pattern."""
    p = Path(spec)
    if p.is_dir():
        files = sorted(f for f in p.iterdir() if f.suffix.lower() in SUFFIXES)
    elif any(ch in str(spec) for ch in "*?["):
        files = sorted(Path(f) for f in glob.glob(str(spec), recursive=True) if Path(f).suffix.lower() in SUFFIXES)
    elif p.exists():
        files = [p]
    else:
        raise FileNotFoundError(f"detect.input={spec}: no such file or folder")
    if not files:
        raise FileNotFoundError(f"detect.input={spec}: no {'/'.join(SUFFIXES)} images there")
    return files


def _to_grey(arr: np.ndarray, path: Path) -> np.ndarray:
    if arr.ndim == 3:
        if arr.shape[2] == 4:  # drop alpha
            arr = arr[..., :3]
        arr = arr.astype(np.float32).mean(axis=2)  # RGB -> grey: the detector sees one channel repeated
    if arr.ndim != 2 or arr.size == 0:
        raise ImageReadError(f"{path}: unsupported image shape {arr.shape}")
    return arr.astype(np.float32)


def read_image(path: str | Path) -> UserImage:
    path = Path(path)
    gsd = None
    if path.suffix.lower() in (".tif", ".tiff"):
        import rasterio
        from rasterio.errors import RasterioIOError

        try:
            with rasterio.open(path) as ds:
                arr = ds.read()
                if ds.crs is not None and ds.crs.is_projected and not ds.transform.is_identity:
                    gsd = float(abs(ds.transform.a)) * float(ds.crs.linear_units_factor[1])
        except RasterioIOError as e:
            raise ImageReadError(f"{path}: not a readable TIFF ({e})") from e
        arr = arr[0] if arr.shape[0] == 1 else np.moveaxis(arr[:3], 0, -1)
    else:
        arr = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
        if arr is None:
            raise ImageReadError(f"{path}: not a readable image (corrupt or not {path.suffix[1:].upper()})")
        if arr.ndim == 3:
            arr = cv2.cvtColor(arr, cv2.COLOR_BGRA2RGB if arr.shape[2] == 4 else cv2.COLOR_BGR2RGB)
    return UserImage(path, _to_grey(arr, path), gsd)


def tile_origins(length: int, tile: int, overlap: int) -> list[int]:
    """Start offsets of tiles of size `tile` covering [0, length) with at least `overlap` px in common."""
    if length <= tile:
        return [0]
    step = tile - overlap
    starts = list(range(0, length - tile, step)) + [length - tile]
    return sorted(set(starts))


def _border_distance(x, y, x0, y0, w, h):
    return np.minimum.reduce([x - x0, y - y0, x0 + w - 1 - x, y0 + h - 1 - y])


def merge_tiles(tables: list[pd.DataFrame], merge_px: float) -> pd.DataFrame:
    """Detections of overlapping tiles (in image pixels, with a `border` column: distance to the edge of
    the tile that saw them): of detections closer than merge_px (or inside each other's rim by half their
    radius), keep the one seen farthest from its tile's edge -- the one with the most context."""
    if not tables:
        return pd.DataFrame(columns=["x", "y", "a", "b", "theta_deg", "score"])
    d = pd.concat(tables, ignore_index=True).sort_values("border", ascending=False, kind="stable")
    xy = d[["x", "y"]].to_numpy()
    a = d["a"].fillna(0).to_numpy()
    keep = np.ones(len(d), bool)
    from scipy.spatial import cKDTree

    tree = cKDTree(xy) if len(xy) else None
    for i in range(len(d)):
        if not keep[i]:
            continue
        r = max(merge_px, 0.5 * a[i])
        for j in tree.query_ball_point(xy[i], r):
            if j > i and keep[j] and np.hypot(*(xy[j] - xy[i])) <= max(merge_px, 0.5 * max(a[i], a[j])):
                keep[j] = False
    return d[keep].drop(columns="border").sort_values(["y", "x"]).reset_index(drop=True)


def detect_image(image: UserImage, detector, model_gsd_m: float, gsd_m: float | None = None, tile: int = 256,
                 overlap: int = 48, merge_px: float = 3.0,
                 normalize: dict | None = None) -> tuple[pd.DataFrame, dict]:  # fmt: skip
    """Detections (x, y, a, b, theta_deg, score) in the input image's own pixels, and facts about the run.

    gsd_m (or the GeoTIFF's own) resamples the image to the detector's model_gsd_m first; without either
    the image is used at its native scale."""
    gsd = gsd_m if gsd_m is not None else image.gsd_m
    scale = 1.0 if gsd is None else float(gsd) / float(model_gsd_m)  # > 1: upsample a coarse image
    px = image.pixels
    if scale != 1.0:
        size = (max(1, round(px.shape[1] * scale)), max(1, round(px.shape[0] * scale)))
        px = cv2.resize(px, size, interpolation=cv2.INTER_AREA if scale < 1 else cv2.INTER_CUBIC)
    H, W = px.shape
    pad_h, pad_w = max(0, tile - H), max(0, tile - W)
    if pad_h or pad_w:  # smaller than the network input: pad with the median, which the contrast stretch ignores
        px = np.pad(px, ((0, pad_h), (0, pad_w)), constant_values=float(np.median(px)))
    tiles, origins = [], []
    for y0 in tile_origins(px.shape[0], tile, overlap):
        for x0 in tile_origins(px.shape[1], tile, overlap):
            tiles.append(normalize_percentile(px[y0 : y0 + tile, x0 : x0 + tile], **(normalize or {})))
            origins.append((x0, y0))
    dets = detector.detect(tiles)
    tables = []
    for (x0, y0), det in zip(origins, dets, strict=True):
        if len(det) == 0:
            continue
        det = det.copy()
        det["border"] = _border_distance(det["x"].to_numpy(), det["y"].to_numpy(), 0, 0, tile, tile)
        det["x"] += x0
        det["y"] += y0
        tables.append(det)
    merged = merge_tiles(tables, merge_px)
    merged = merged[(merged["x"] <= W - 0.5) & (merged["y"] <= H - 0.5)]  # not in the padding
    out = merged.copy()
    out["x"] = (merged["x"] + 0.5) / scale - 0.5
    out["y"] = (merged["y"] + 0.5) / scale - 0.5
    out["a"], out["b"] = merged["a"] / scale, merged["b"] / scale
    info = {"scale": scale, "gsd_m": gsd, "tiles": len(tiles), "width": image.pixels.shape[1],
            "height": image.pixels.shape[0]}  # fmt: skip
    return out.reset_index(drop=True), info


def overlay_png(image: UserImage, det: pd.DataFrame, path: Path) -> Path:
    """The input with its detections drawn (red ellipses, green centers)."""
    grey = normalize_percentile(image.pixels)
    rgb = cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR)
    for r in det.itertuples():
        center = (int(round(r.x * 16)), int(round(r.y * 16)))
        if np.isfinite(r.a) and np.isfinite(r.b):
            axes = (int(round(r.a * 16)), int(round(r.b * 16)))
            cv2.ellipse(rgb, center, axes, float(r.theta_deg), 0, 360, (0, 0, 255), 1, cv2.LINE_AA, 4)
        cv2.circle(rgb, center, 16, (0, 255, 0), -1, cv2.LINE_AA, 4)
    path.parent.mkdir(parents=True, exist_ok=True)
    cv2.imwrite(str(path), rgb)
    return path

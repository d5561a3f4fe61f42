"""Training targets: the catalog craters a camera sees, drawn as a rim ring and a center disk.

Both are drawn anti-aliased at 1/16-pixel precision (OpenCV's fixed-point `shift`), so a label is not
snapped to whole pixels: the detector can then learn sub-pixel centers. The rim is the crater's
circle on the sphere projected through the camera, so it is exactly what the image shows.

Degradation-aware labels: a catalog lists craters that erosion, infill and younger impacts have all but
erased, and a detector cannot be taught (or scored on) what the image does not show. Given the terrain
heights under the camera, each crater's surviving relief -- its rim-to-floor height difference as a fraction
of a fresh crater's (Pike 1977) -- is measured, and only craters with at least `min_relief` are drawn.
Every crater stays in the table (with its `relief` and whether it was `labelled`), so a detection of a
faint one is still a match, not a false alarm.
"""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd

from trn.data.catalog.index import CraterIndex
from trn.geo.cameras import Camera, Pose
from trn.geo.frames import small_circle
from trn.world.morphology import dimensions

SHIFT = 4  # fixed-point bits for cv2 drawing: 1/16 px
RIM, CENTER = 0, 1  # channels of the target


def crater_labels(
    index: CraterIndex,
    camera: Camera,
    pose: Pose,
    min_diameter_km: float = 1.5,
    rim_width_px: int = 2,
    center_radius_px: float = 2.0,
    rim_points: int = 72,
    min_relief: float | None = None,
    dem: np.ndarray | None = None,
    transition_km: float = 15.0,
) -> tuple[np.ndarray, pd.DataFrame]:
    """Two-channel uint8 target (H, W, 2) -- rim, center -- and one row per crater in view: catalog row,
    id, diameter_km, pixel center (x, y), the fitted pixel ellipse (a, b, theta_deg), `relief` (see
    `crater_relief`; NaN without `dem`, the terrain heights in metres rendered by the same camera and
    pose) and `labelled` (drawn in the target: relief >= min_relief, or no relief known)."""
    target = np.zeros((camera.height, camera.width, 2), np.uint8)
    idx, uv = index.in_view(camera, pose, min_diameter_km)
    rows, rings = [], []
    if len(idx):
        rims = small_circle(index.unit[idx], index.diameter_m[idx] / 2 / index.radius, rim_points) * index.radius
        rim_uv, _ = camera.project(pose, rims.reshape(-1, 3))
        rim_uv = rim_uv.reshape(len(idx), rim_points, 2)
        for k, i in enumerate(idx):
            ring = rim_uv[k]
            if not np.isfinite(ring).all():  # part of the rim behind the limb (pinhole at the horizon)
                continue
            (_, _), (w, h), angle = cv2.fitEllipse(ring.astype(np.float32))
            a, b, theta = (w / 2, h / 2, angle) if w >= h else (h / 2, w / 2, angle + 90.0)
            rows.append((int(i), uv[k, 0], uv[k, 1], a, b, theta % 180.0))
            rings.append(ring)
    table = pd.DataFrame(rows, columns=["catalog_row", "x", "y", "a", "b", "theta_deg"])
    table["catalog_row"] = table["catalog_row"].astype(np.int64)
    at = table["catalog_row"].to_numpy()
    table.insert(1, "crater_id", index.catalog["id"].to_numpy()[at])
    table.insert(2, "diameter_km", index.catalog["diameter_km"].to_numpy()[at])
    table["relief"] = crater_relief(dem, table, transition_km) if dem is not None else np.nan
    table["labelled"] = ~(table["relief"] < min_relief) if min_relief is not None else True  # NaN: labelled
    rim, center = np.zeros(target.shape[:2], np.uint8), np.zeros(target.shape[:2], np.uint8)
    scale = 1 << SHIFT
    for ring, r in zip(rings, table.itertuples(), strict=True):
        if not r.labelled:
            continue
        cv2.polylines(rim, [np.rint(ring * scale).astype(np.int32)], True, 255, rim_width_px, cv2.LINE_AA, SHIFT)
        c = np.rint(np.array([r.x, r.y]) * scale).astype(int)
        cv2.circle(center, (int(c[0]), int(c[1])), int(round(center_radius_px * scale)), 255, -1, cv2.LINE_AA, SHIFT)
    target[..., RIM], target[..., CENTER] = rim, center
    return target, table


def crater_relief(dem: np.ndarray, table: pd.DataFrame, transition_km: float = 15.0) -> np.ndarray:
    """Each crater's surviving relief: the mean height on its rim (0.85-1.15 rim radii) minus the mean
    on its floor (inside 0.35), over a fresh crater's depth + rim height (1 fresh, ~0 erased; a tilted
    plain cancels out). `dem` (H, W) in metres under the same camera; NaN where a crater's rim or floor
    is out of the frame's pixels."""
    H, W = dem.shape
    out = np.full(len(table), np.nan)
    for k, r in enumerate(table.itertuples()):
        reach = int(np.ceil(1.15 * r.a)) + 1
        x0, x1 = max(0, int(r.x) - reach), min(W, int(r.x) + reach + 2)
        y0, y1 = max(0, int(r.y) - reach), min(H, int(r.y) + reach + 2)
        if x0 >= x1 or y0 >= y1:
            continue
        v, u = np.mgrid[y0:y1, x0:x1]
        t = np.deg2rad(r.theta_deg)
        du, dv = u - r.x, v - r.y
        rho = np.hypot((du * np.cos(t) + dv * np.sin(t)) / r.a, (-du * np.sin(t) + dv * np.cos(t)) / max(r.b, 1e-6))
        patch = dem[y0:y1, x0:x1]
        ring, floor = patch[(rho > 0.85) & (rho < 1.15)], patch[rho < 0.35]
        if len(ring) < 4 or len(floor) == 0:
            continue
        fresh = dimensions(float(r.diameter_km), transition_km)
        out[k] = (ring.mean() - floor.mean()) / (fresh["depth"] + fresh["rim"])
    return out


def target_to_png(target: np.ndarray) -> np.ndarray:
    """The paper's single image container: RGB with rim in R, center in G (B unused)."""
    rgb = np.zeros((*target.shape[:2], 3), np.uint8)
    rgb[..., 0], rgb[..., 1] = target[..., RIM], target[..., CENTER]
    return rgb

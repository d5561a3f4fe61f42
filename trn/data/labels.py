"""Training targets: the catalog craters a camera sees, drawn as a rim ring and a center disk.

Both are drawn anti-aliased at 1/16-pixel precision (OpenCV's fixed-point `shift`), so a label is not
snapped to whole pixels: the detector can then learn sub-pixel centers. The rim is the crater's
circle on the sphere projected through the camera, so it is exactly what the image shows.
"""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd

from trn.data.catalog.index import CraterIndex
from trn.geo.cameras import Camera, Pose
from trn.geo.frames import small_circle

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
) -> tuple[np.ndarray, pd.DataFrame]:
    """Two-channel uint8 target (H, W, 2) -- rim, center -- and one row per labelled crater:
    catalog row, id, diameter_km, pixel center (x, y) and the fitted pixel ellipse (a, b, theta_deg)."""
    target = np.zeros((camera.height, camera.width, 2), np.uint8)
    idx, uv = index.in_view(camera, pose, min_diameter_km)
    rows = []
    if len(idx):
        rims = small_circle(index.unit[idx], index.diameter_m[idx] / 2 / index.radius, rim_points) * index.radius
        rim_uv, _ = camera.project(pose, rims.reshape(-1, 3))
        rim_uv = rim_uv.reshape(len(idx), rim_points, 2)
        rim, center = np.zeros(target.shape[:2], np.uint8), np.zeros(target.shape[:2], np.uint8)
        scale = 1 << SHIFT
        for k, i in enumerate(idx):
            ring = rim_uv[k]
            if not np.isfinite(ring).all():  # part of the rim behind the limb (pinhole at the horizon)
                continue
            cv2.polylines(rim, [np.rint(ring * scale).astype(np.int32)], True, 255, rim_width_px, cv2.LINE_AA, SHIFT)
            c = np.rint(uv[k] * scale).astype(int)
            cv2.circle(
                center,
                (int(c[0]), int(c[1])),
                int(round(center_radius_px * scale)),
                255,
                -1,
                cv2.LINE_AA,
                SHIFT,
            )
            (_, _), (w, h), angle = cv2.fitEllipse(ring.astype(np.float32))
            a, b, theta = (w / 2, h / 2, angle) if w >= h else (h / 2, w / 2, angle + 90.0)
            rows.append((int(i), uv[k, 0], uv[k, 1], a, b, theta % 180.0))
        target[..., RIM], target[..., CENTER] = rim, center
    table = pd.DataFrame(rows, columns=["catalog_row", "x", "y", "a", "b", "theta_deg"])
    table["catalog_row"] = table["catalog_row"].astype(np.int64)
    at = table["catalog_row"].to_numpy()
    table.insert(1, "crater_id", index.catalog["id"].to_numpy()[at])
    table.insert(2, "diameter_km", index.catalog["diameter_km"].to_numpy()[at])
    return target, table


def target_to_png(target: np.ndarray) -> np.ndarray:
    """The paper's single image container: RGB with rim in R, center in G (B unused)."""
    rgb = np.zeros((*target.shape[:2], 3), np.uint8)
    rgb[..., 0], rgb[..., 1] = target[..., RIM], target[..., CENTER]
    return rgb

"""Spatial index over a catalog: which craters a camera sees, in well under a millisecond.

Craters are points on the unit sphere in a KD-tree; a field of view is a cone around the image
center, i.e. a ball of chord radius 2 sin(angle / 2) around its unit vector -- no special case at the
poles or the antimeridian.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy.spatial import cKDTree

from trn.geo.cameras import Camera, Pose
from trn.geo.constants import R_MOON
from trn.geo.frames import latlon_to_unit


class CraterIndex:
    def __init__(self, catalog: pd.DataFrame, radius: float = R_MOON):
        self.catalog = catalog.reset_index(drop=True)
        self.radius = radius
        self.unit = latlon_to_unit(
            np.radians(self.catalog["lat"].to_numpy()), np.radians(self.catalog["lon"].to_numpy())
        )
        self.diameter_m = self.catalog["diameter_km"].to_numpy() * 1e3
        self.tree = cKDTree(self.unit)

    def __len__(self) -> int:
        return len(self.catalog)

    def query_cone(self, direction: np.ndarray, angle: float) -> np.ndarray:
        """Row indices of the craters whose centers lie within `angle` (rad) of `direction`."""
        direction = np.asarray(direction, dtype=float)
        direction = direction / np.linalg.norm(direction)
        chord = 2.0 * np.sin(min(angle, np.pi) / 2.0)
        return np.sort(np.asarray(self.tree.query_ball_point(direction, chord), dtype=np.int64))

    def in_view(self, camera: Camera, pose: Pose, min_diameter_km: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the craters >= min_diameter_km whose centers the camera sees, and those centers'
        pixel coordinates (N, 2)."""
        center, angle = camera.footprint_radius(pose)
        idx = self.query_cone(center, angle * (1 + 1e-9) + 1e-12)
        idx = idx[self.diameter_m[idx] >= min_diameter_km * 1e3]
        uv, seen = camera.project(pose, self.unit[idx] * self.radius)
        return idx[seen], uv[seen]

    def seen_craters(self, camera: Camera, pose: Pose) -> dict[str, np.ndarray]:
        """The craters in view as a detection-like table (dict of arrays): catalog_row, pixel center x, y (of
        the rim's image: `Camera.rim_centre_points`) and apparent semi-axis a (px) -- what a perfect detector
        would report, and what a matcher compares to."""
        rows, uv = self.in_view(camera, pose)
        centres, radii = self.unit[rows] * self.radius, self.diameter_m[rows] / 2
        a = radii * camera.pixels_per_metre(pose, centres)
        if camera.perspective and len(rows):  # the centre of the rim's image, as a detector sees it
            uv = camera.project(pose, camera.rim_centre_points(pose, centres, radii))[0]
        return {"catalog_row": rows, "x": uv[:, 0], "y": uv[:, 1], "a": a}

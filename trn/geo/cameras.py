"""Camera models. Each one both *projects* Moon-fixed points into pixels for a pose (the EKF's
measurement function) and gives the *surface point seen by each pixel* (what the renderer samples),
so rendered images and measurements agree by construction.

Pixel convention: pixel (col i, row j) has its center at (u, v) = (i, j); the image spans
[-0.5, W-0.5] x [-0.5, H-0.5]. u grows to the right, v downwards. A pose's attitude C has rows
x (image right), y (image down), z (boresight) in the Moon-fixed frame.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from trn.geo.constants import R_MOON
from trn.geo.frames import angular_distance, enu_basis, unit_to_latlon


@dataclass(frozen=True)
class Pose:
    r: np.ndarray  # (3,) position, Moon-fixed, m
    C: np.ndarray  # (3, 3) rows: camera x, y, z axes in the Moon-fixed frame


def nadir_pose(r) -> Pose:
    """Boresight to the Moon's center, image up = north (the paper's north-up nadir patches)."""
    r = np.asarray(r, dtype=float)
    x, y, z = float(r[0]), float(r[1]), float(r[2])
    rho = math.hypot(x, y)
    n = math.sqrt(rho * rho + z * z)
    if rho > 0:  # scalar fast path (the filter calls this several times per frame)
        ce, se = x / rho, y / rho  # cos, sin of longitude
        cl, sl = rho / n, z / n  # cos, sin of latitude
        east = (-se, ce, 0.0)
        north = (-sl * ce, -sl * se, cl)
        up = (cl * ce, cl * se, sl)
        return Pose(r=r, C=np.array([east, [-v for v in north], [-v for v in up]]))
    lat, lon = unit_to_latlon(r)
    east, north, up = enu_basis(lat, lon)
    return Pose(r=r, C=np.stack([east, -north, -up]))


class Camera(ABC):
    width: int
    height: int
    radius: float = R_MOON

    @property
    def center(self) -> tuple[float, float]:
        return (self.width - 1) / 2.0, (self.height - 1) / 2.0

    def in_frame(self, uv: np.ndarray) -> np.ndarray:
        u, v = uv[..., 0], uv[..., 1]
        return (u >= -0.5) & (u <= self.width - 0.5) & (v >= -0.5) & (v <= self.height - 0.5)

    @abstractmethod
    def project(self, pose: Pose, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pixels (N, 2) of Moon-fixed points (N, 3) and whether each is seen (in front, in frame)."""

    @abstractmethod
    def rays_to_surface(self, pose: Pose, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Surface points (..., 3) seen at pixels uv (..., 2), and which pixels see the surface."""

    @abstractmethod
    def pixels_per_metre(self, pose: Pose, points: np.ndarray) -> np.ndarray:
        """Image scale (px/m) at each point (N,): a crater of diameter D there looks D * scale px wide."""

    #: Whether a crater rim's image is centred off its centre's projection (`rim_centre_points`).
    perspective: bool = False

    def rim_centre_points(self, pose: Pose, centres: np.ndarray, radii_m: np.ndarray) -> np.ndarray:
        """Moon-fixed points (N, 3) whose projections are the centres of the images of the crater rims --
        circles of radius radii_m (N,) on the sphere around `centres` (N, 3) -- which is what a detector
        fitting an ellipse to a rim reports. A parallel projection maps a circle's centre to its ellipse's
        centre, and the rim's plane lies only its sagitta (r^2 / 2R, metres) below the centre: the centres
        themselves."""
        return np.asarray(centres, dtype=float)

    def pixel_grid(self) -> np.ndarray:
        v, u = np.mgrid[0 : self.height, 0 : self.width].astype(float)
        return np.stack([u, v], axis=-1)

    def surface_points(self, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        """The surface point of every pixel (H, W, 3) and the mask of pixels that see the surface."""
        return self.rays_to_surface(pose, self.pixel_grid())

    def footprint_radius(self, pose: Pose) -> tuple[np.ndarray, float]:
        """Direction of the image center on the surface and the angle (rad) around it that holds the
        whole frame: the cone a catalog query must search."""
        h, w = self.height, self.width
        border = np.array(
            [[-0.5, -0.5], [w - 0.5, -0.5], [-0.5, h - 0.5], [w - 0.5, h - 0.5], [(w - 1) / 2, -0.5],
             [(w - 1) / 2, h - 0.5], [-0.5, (h - 1) / 2], [w - 0.5, (h - 1) / 2]]
        )  # fmt: skip
        center_pt, center_ok = self.rays_to_surface(pose, np.array(self.center))
        pts, ok = self.rays_to_surface(pose, border)
        center = center_pt / np.linalg.norm(center_pt) if center_ok else -pose.C[2]
        if not ok.all():  # the frame sees past the limb: everything up to the horizon
            horizon = np.arccos(min(1.0, self.radius / np.linalg.norm(pose.r)))
            sub = pose.r / np.linalg.norm(pose.r)
            return sub, float(horizon)
        return center, float(angular_distance(center, pts / np.linalg.norm(pts, axis=-1, keepdims=True)).max())


class OrthoCamera(Camera):
    """The paper's patch: an orthographic view of the sphere onto the plane normal to the boresight,
    `footprint_km` wide, centered where the boresight meets the surface. Pixel positions depend only on
    the direction of r (and the attitude), never on the altitude."""

    def __init__(self, width: int = 256, height: int = 256, footprint_km: float = 100.0, radius: float = R_MOON):
        self.width, self.height, self.radius = int(width), int(height), float(radius)
        self.gsd = footprint_km * 1e3 / self.width  # m per pixel

    def project(self, pose: Pose, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.asarray(points, dtype=float)
        local = points @ pose.C.T  # (N, 3): along x, y, boresight
        cx, cy = self.center
        uv = np.stack([cx + local[..., 0] / self.gsd, cy + local[..., 1] / self.gsd], axis=-1)
        front = local[..., 2] < 0  # on the hemisphere that faces the camera
        return uv, front & self.in_frame(uv)

    def pixels_per_metre(self, pose: Pose, points: np.ndarray) -> np.ndarray:
        return np.full(len(points), 1.0 / self.gsd)

    def _plane(self, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Per-pixel offsets along x, y and the depth to the sphere: independent of the pose."""
        cx, cy = self.center
        x, y = (uv[..., 0] - cx) * self.gsd, (uv[..., 1] - cy) * self.gsd
        h2 = self.radius**2 - x**2 - y**2
        ok = h2 >= 0
        return x, y, np.sqrt(np.where(ok, h2, 0.0)), ok

    def rays_to_surface(self, pose: Pose, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self._to_world(pose, *self._plane(np.asarray(uv, dtype=float)))

    @staticmethod
    def _to_world(pose: Pose, x, y, depth, ok) -> tuple[np.ndarray, np.ndarray]:
        pts = x[..., None] * pose.C[0] + y[..., None] * pose.C[1] - depth[..., None] * pose.C[2]
        return pts, ok

    def surface_points(self, pose: Pose) -> tuple[np.ndarray, np.ndarray]:
        if getattr(self, "_grid", None) is None:  # every frame uses the same pixel grid: compute it once,
            x, y, depth, ok = self._plane(self.pixel_grid())  # as (x, y, -depth) rows: one matrix product a frame
            self._grid = np.stack([x, y, -depth], axis=-1), ok
        grid, ok = self._grid
        return grid @ pose.C, ok


class PinholeCamera(Camera):
    """A perspective camera: apparent scale carries altitude. Intrinsics from the field of view (deg,
    across the width) or a focal length in pixels; the default sees 100 km at 100 km altitude."""

    def __init__(
        self,
        width: int = 256,
        height: int = 256,
        fov_deg: float | None = None,
        focal_px: float | None = None,
        radius: float = R_MOON,
    ):
        self.width, self.height, self.radius = int(width), int(height), float(radius)
        if focal_px is None:
            fov = np.radians(fov_deg) if fov_deg is not None else 2 * np.arctan(50.0 / 100.0)
            focal_px = (self.width / 2.0) / np.tan(fov / 2.0)
        self.f = float(focal_px)

    def project(self, pose: Pose, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.asarray(points, dtype=float)
        rel = points - pose.r
        pc = rel @ pose.C.T
        z = pc[..., 2]
        zs = np.where(z > 0, z, np.nan)
        cx, cy = self.center
        uv = np.stack([cx + self.f * pc[..., 0] / zs, cy + self.f * pc[..., 1] / zs], axis=-1)
        # In front of the camera, and on the side of the sphere that faces it (not behind the limb).
        facing = np.einsum("...i,...i->...", rel, points) < 0
        seen = (z > 0) & facing
        with np.errstate(invalid="ignore"):  # NaN (behind the camera) compares False: not in frame
            return uv, seen & self.in_frame(uv)

    def pixels_per_metre(self, pose: Pose, points: np.ndarray) -> np.ndarray:
        depth = (np.asarray(points, dtype=float) - pose.r) @ pose.C[2]
        return self.f / np.maximum(depth, 1e-9)

    perspective = True

    def rim_centre_points(self, pose: Pose, centres: np.ndarray, radii_m: np.ndarray) -> np.ndarray:
        """Under perspective the image of a circle is an ellipse whose centre is not the projection of the
        circle's centre unless the circle faces the camera. A rim off the nadir lies on a plane tilted by its
        angle from the nadir (the Moon curves away) and its sagitta below its centre: the projected centre is
        then off the ellipse's by -1.3e-4 x (a / 10 px)^2 of its distance from the image centre (an inward
        scale: 100 km up, a 20 px crater 105 px from the centre, 0.054 px) -- a bias every crater shares in
        direction, which the filter would read as altitude.

        The ellipse's centre is the pole of the line at infinity: with the rim's plane spanned by e1, e2 at
        centre c (camera frame, z the boresight) and radius rho, the dual conic is H diag(rho^2, rho^2, -1) H'
        (H = K [e1 e2 c]), whose product with (0, 0, 1) is K (c_z c - rho^2 (z - n_z n)): the projection of
        the point c - rho^2 / c_z (z - n_z n), n the rim's normal (Hartley & Zisserman 2004, Sec. 8.3 and
        result 2.16)."""
        c = np.asarray(centres, dtype=float)
        rad = np.linalg.norm(c, axis=-1)
        n = c / rad[..., None]
        angle = np.asarray(radii_m, dtype=float) / rad  # the rim: a small circle of that geodesic radius
        rim = n * (rad * np.cos(angle))[..., None]
        rho = rad * np.sin(angle)
        cc = (rim - pose.r) @ pose.C.T  # camera frame
        nc = n @ pose.C.T
        toward = np.array([0.0, 0.0, 1.0]) - nc[..., 2:3] * nc  # the boresight's part in the rim's plane
        w = cc - (rho**2 / np.where(cc[..., 2] > 0, cc[..., 2], np.inf))[..., None] * toward
        return pose.r + w @ pose.C

    def rays_to_surface(self, pose: Pose, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        uv = np.asarray(uv, dtype=float)
        cx, cy = self.center
        d_cam = np.stack([(uv[..., 0] - cx) / self.f, (uv[..., 1] - cy) / self.f, np.ones(uv.shape[:-1])], axis=-1)
        d = d_cam @ pose.C  # camera -> Moon-fixed
        a = np.sum(d * d, axis=-1)
        b = d @ pose.r
        c = pose.r @ pose.r - self.radius**2
        disc = b * b - a * c
        ok = disc >= 0
        t = (-b - np.sqrt(np.where(ok, disc, 0.0))) / a
        ok &= t > 0
        return pose.r + t[..., None] * d, ok

"""``dem+sun``: a map source that shades a DEM on the fly for any sun direction, in the camera's own
pixel grid (uniform ground sampling, so slopes and cast shadows are right at every latitude)."""

from __future__ import annotations

import cv2
import numpy as np

from trn.data.maps import GeoTiffMap
from trn.geo.cameras import Camera, OrthoCamera, PinholeCamera, Pose
from trn.world.shading import cast_shadows, lunar_lambert, sun_vector


def with_margin(camera: Camera, margin: int) -> Camera:
    """The same camera seeing `margin` more pixels on every side (shadows come from outside the frame)."""
    if isinstance(camera, OrthoCamera):
        w = camera.width + 2 * margin
        return OrthoCamera(w, camera.height + 2 * margin, camera.gsd * w / 1e3, camera.radius)
    if isinstance(camera, PinholeCamera):
        return PinholeCamera(
            camera.width + 2 * margin, camera.height + 2 * margin, focal_px=camera.f, radius=camera.radius
        )
    raise TypeError(f"dem+sun cannot widen a {type(camera).__name__}")


class DemSunMap:
    def __init__(
        self,
        dem: GeoTiffMap,
        albedo: GeoTiffMap | None = None,
        sun_azimuth_deg: float = 90.0,
        sun_elevation_deg: float = 20.0,
        lunar_lambert_L: float = 0.7,
        margin_px: int = 64,
        fill: float | None = None,
        penumbra_px: float = 0.0,
    ):
        self.dem, self.albedo = dem, albedo
        self.sun_azimuth_deg, self.sun_elevation_deg = float(sun_azimuth_deg), float(sun_elevation_deg)
        self.L, self.margin = float(lunar_lambert_L), int(margin_px)
        # Shadows: None keeps the hard 3 %-of-albedo floor; a number lights them by that share of the patch's
        # mean radiance (light scattered from the sunlit terrain), with edges softened over penumbra_px (the
        # sun's 0.5 deg disc and the camera's blur), as the training scenes are shaded (trn.world.scene).
        self.fill, self.penumbra_px = (None if fill is None else float(fill)), float(penumbra_px)
        if self.fill is not None and not 0 <= self.fill < 1:
            raise ValueError(f"fill={fill}: expected a share of the mean radiance in [0, 1)")

    def close(self) -> None:
        self.dem.close()
        if self.albedo is not None:
            self.albedo.close()

    def prefetch(self, camera: Camera, poses) -> None:
        """Let maps built on demand make what these poses (with the shading margin) will read."""
        big = with_margin(camera, self.margin)
        for layer in (self.dem, self.albedo):
            if layer is not None and hasattr(layer, "prefetch"):
                layer.prefetch(big, poses)

    def render(
        self,
        camera: Camera,
        pose: Pose,
        sun_azimuth_deg: float | None = None,
        sun_elevation_deg: float | None = None,
        fill: float | None = None,
    ) -> np.ndarray:
        """The patch shaded for the map's sun, or for this frame's (a domain-randomised SensorMap's draw)."""
        az = self.sun_azimuth_deg if sun_azimuth_deg is None else float(sun_azimuth_deg)
        el = self.sun_elevation_deg if sun_elevation_deg is None else float(sun_elevation_deg)
        fill = self.fill if fill is None else float(fill)
        m = self.margin
        big = with_margin(camera, m)
        z = self.dem.render(big, pose).astype(float)
        a = self.albedo.render(big, pose).astype(float) if self.albedo is not None else 1.0
        gsd = camera.gsd if isinstance(camera, OrthoCamera) else (np.linalg.norm(pose.r) - camera.radius) / camera.f
        # Image x is east, image y is south for the nadir north-up poses trn renders.
        dz_de = np.gradient(z, axis=1) / gsd
        dz_dn = -np.gradient(z, axis=0) / gsd
        sun = sun_vector(az, el)
        radiance = lunar_lambert(dz_de, dz_dn, sun, a, self.L)
        toward = np.array([sun[0], -sun[1]])
        toward = toward / max(np.abs(toward).max(), 1e-12)  # one pixel per step along the major axis
        step_m = gsd * float(np.hypot(*toward))
        shadow = cast_shadows(z, (toward[0], toward[1]), step_m, el, max_steps=m * 4)
        if fill is None:
            radiance = np.where(shadow | (radiance <= 0), 0.03 * np.asarray(a) * np.ones_like(radiance), radiance)
            return radiance[m:-m, m:-m].astype(np.float32)
        soft = (shadow | (radiance <= 0)).astype(np.float32)
        if self.penumbra_px > 0:
            soft = cv2.GaussianBlur(soft, (0, 0), self.penumbra_px)
        ambient = fill * float(radiance[~shadow].mean()) if (~shadow).any() else 0.0
        radiance = radiance * (1.0 - soft) + ambient * soft
        return radiance[m:-m, m:-m].astype(np.float32)

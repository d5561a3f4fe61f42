"""A camera's radiometric chain, from scene radiance to 8-bit counts: optics blur, photon shot noise,
read noise, gain and offset, a gamma (companding) curve and quantisation.

- Blur: a Gaussian point-spread function of sigma (px), the usual approximation of an imager's system MTF
  (MTF(f) = exp(-2 pi^2 sigma^2 f^2)); the LROC cameras' measured MTFs at Nyquist (Robinson et al. 2010,
  "Lunar Reconnaissance Orbiter Camera (LROC) instrument overview") correspond to sigma of about 0.5-1 px.
- Noise: the photon-transfer model (Janesick 2007, "Photon Transfer"): signal S electrons has Poisson shot
  noise of variance S, plus Gaussian read noise sigma_r electrons, then DN = offset + gain x electrons.
- Companding: DN' = DN^gamma before quantising to `bits` (the NAC/WAC 12-to-8-bit companding tables are
  square-root-like, gamma near 0.5; a processed product is closer to linear).
"""

from __future__ import annotations

import cv2
import numpy as np


def psf_blur(image: np.ndarray, sigma_px: float) -> np.ndarray:
    """Gaussian point-spread function of sigma_px (no blur at 0)."""
    if sigma_px <= 0:
        return image.astype(np.float32)
    return cv2.GaussianBlur(image.astype(np.float32), (0, 0), float(sigma_px), borderType=cv2.BORDER_REFLECT)


def expose(radiance: np.ndarray, rng: np.random.Generator, full_well_e: float = 20000.0, fill_fraction: float = 0.7,
           read_noise_e: float = 20.0, offset: float = 0.0, gamma: float = 1.0, bits: int = 8,
           psf_sigma_px: float = 0.7) -> np.ndarray:  # fmt: skip
    """8-bit (or `bits`) counts of a radiance image: its 99.5th percentile fills `fill_fraction` of the
    full well; blur, shot and read noise, offset (fraction of full scale), gamma, quantisation."""
    r = psf_blur(radiance, psf_sigma_px)
    ref = float(np.percentile(r, 99.5)) or 1.0
    electrons = np.clip(r / ref * fill_fraction * full_well_e, 0, None)
    electrons = rng.poisson(electrons).astype(np.float32) + rng.normal(0, read_noise_e, r.shape).astype(np.float32)
    v = np.clip(offset + electrons / full_well_e, 0.0, 1.0) ** gamma
    top = (1 << bits) - 1
    out = np.rint(v * top)
    return out.astype(np.uint8 if bits <= 8 else np.uint16)


#: The blur range (Gaussian PSF sigma, px) a domain-randomised sensor draws from by default.
PSF_SIGMA_RANGE_PX = (0.3, 1.1)


def random_sensor(rng: np.random.Generator, psf_sigma_px: tuple[float, float] = PSF_SIGMA_RANGE_PX) -> dict:
    """Domain-randomised sensor settings: blur (uniform over `psf_sigma_px`, px), well depth, read noise,
    offset, gamma."""
    return {
        "psf_sigma_px": float(rng.uniform(*psf_sigma_px)),
        "full_well_e": float(np.exp(rng.uniform(np.log(2000), np.log(60000)))),
        "fill_fraction": float(rng.uniform(0.3, 0.95)),
        "read_noise_e": float(rng.uniform(2.0, 40.0)),
        "offset": float(rng.uniform(0.0, 0.1)),
        "gamma": float(rng.uniform(0.5, 1.3)),
    }


#: What `SensorMap(randomize=...)` may draw per frame, and the defaults: the training scenes' ranges
#: (trn.detect.scenes.SceneDataset): any sun azimuth, elevation low + (high - low) u^power (low suns, the
#: strongest cue, more often), shadow fill (scattered light), and a random sensor (`random_sensor`).
RANDOMIZE_DEFAULTS = {"sun_azimuth_deg": (0.0, 360.0), "sun_elevation_deg": (5.0, 55.0), "elevation_power": 1.3,
                      "fill": (0.01, 0.12), "sensor": True, "psf_sigma_px": PSF_SIGMA_RANGE_PX}  # fmt: skip


class SensorMap:
    """A map seen through a camera's radiometric chain: each rendered patch of `source` (radiance, e.g. the
    DEM shaded for a sun: `trn.data.dem_sun.DemSunMap`) exposed by `expose` with fixed `sensor` settings.

    The noise of a frame is seeded by `seed` and the camera's position (to the millimetre), so a frame renders
    the same every time (the Monte Carlo's detection caches stay valid) while two frames, or two truths, draw
    independent noise.

    `randomize` (a dict, keys of RANDOMIZE_DEFAULTS; {} for all the defaults): domain randomisation for training
    on the world's patches -- each frame drawn under its own sun (the source must take one: DemSunMap) and, with
    `sensor: true`, its own sensor, from the same per-frame seed, so a dataset built twice is the same."""

    def __init__(self, source, sensor: dict | None = None, seed: int = 0, randomize: dict | None = None):
        self.source, self.seed = source, int(seed)
        known = {"psf_sigma_px", "full_well_e", "fill_fraction", "read_noise_e", "offset", "gamma", "bits"}
        unknown = sorted(set(sensor or {}) - known)
        if unknown:
            raise ValueError(f"map.sensor: unknown key(s) {unknown}; expected some of {sorted(known)}")
        self.sensor = dict(sensor or {})
        self.randomize = None
        if randomize is not None:
            unknown = sorted(set(randomize) - set(RANDOMIZE_DEFAULTS))
            if unknown:
                raise ValueError(f"map.randomize: unknown key(s) {unknown}; expected some of "
                                 f"{sorted(RANDOMIZE_DEFAULTS)}")  # fmt: skip
            self.randomize = {**RANDOMIZE_DEFAULTS, **dict(randomize)}
            lo, hi = (float(v) for v in self.randomize["sun_elevation_deg"])
            if not 0 < lo <= hi < 90:
                raise ValueError(f"map.randomize.sun_elevation_deg={[lo, hi]}: expected 0 < low <= high < 90")
            if not hasattr(source, "sun_elevation_deg"):
                raise ValueError(f"map.randomize draws a sun per frame: map.source ({type(source).__name__}) "
                                 f"has none to set (use trn.world.world_dem_sun)")  # fmt: skip

    def close(self) -> None:
        if hasattr(self.source, "close"):
            self.source.close()

    def prefetch(self, camera, poses) -> None:
        if hasattr(self.source, "prefetch"):
            self.source.prefetch(camera, poses)

    def frame_rng(self, pose) -> np.random.Generator:
        mm = np.rint(np.asarray(pose.r, float) * 1e3).astype(np.int64)
        return np.random.default_rng([self.seed, *(int(v) & 0xFFFFFFFF for v in mm)])

    def draw(self, rng: np.random.Generator) -> tuple[dict, dict]:
        """This frame's sun (keyword arguments of the source's render) and sensor settings."""
        if self.randomize is None:
            return {}, self.sensor
        d = self.randomize
        (a0, a1), (e0, e1), (f0, f1) = d["sun_azimuth_deg"], d["sun_elevation_deg"], d["fill"]
        sun = {"sun_azimuth_deg": float(rng.uniform(a0, a1)),
               "sun_elevation_deg": float(e0 + (e1 - e0) * rng.uniform() ** float(d["elevation_power"])),
               "fill": float(rng.uniform(f0, f1))}  # fmt: skip
        sensor = random_sensor(rng, tuple(d["psf_sigma_px"])) if d["sensor"] else self.sensor
        return sun, sensor

    def render(self, camera, pose) -> np.ndarray:
        rng = self.frame_rng(pose)
        sun, sensor = self.draw(rng)
        return expose(self.source.render(camera, pose, **sun), rng, **sensor)

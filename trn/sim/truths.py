"""The truths a Monte Carlo samples: each realization is its own true trajectory (its start spread over the
region, then drawn from the dispersions of the nominal one), its own attitude-knowledge errors and its own
errors of the catalog the filter matches against -- so its frames, the craters in view and the detector's
errors are its own.

Every default magnitude is from a cited source (conf/task/monte_carlo.yaml says which):
- attitude: star-tracker noise, white per frame, and a fixed camera misalignment per realization;
- catalog: crater centre and diameter errors between the world (what is rendered) and the catalog;
- intrinsics: the focal length (pinhole) or pixel scale (orthographic patch) the filter believes.

Pure functions of a generator: realization j of a run seeded `seed` draws from `[seed, STREAM, j]`, so a
trial's truth does not depend on how many realizations or trials the run has.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from trn.geo.cameras import Camera, OrthoCamera, PinholeCamera, Pose, nadir_pose

ARCSEC = math.pi / (180.0 * 3600.0)

#: Generator streams (the middle seed word) of the truth's random draws, apart from the trials' [seed, i].
TRUTH_STREAM, ATTITUDE_STREAM, CATALOG_STREAM, INTRINSICS_STREAM = 1_000_001, 1_000_002, 1_000_003, 1_000_004
#: ... the spread of the truths' starts, and the planning arcs the filter's gravity model is fitted over.
SPREAD_STREAM, PLAN_STREAM = 1_000_005, 1_000_006


def rng_for(seed: int, stream: int, realization: int) -> np.random.Generator:
    return np.random.default_rng([int(seed), int(stream), int(realization)])


# -- the true trajectory -----------------------------------------------------------------------------
@dataclass
class Dispersions:
    """1-sigma dispersions of the true initial state around the nominal trajectory (data.datasets.trajectory):
    along-track phase, start longitude (node), altitude, inclination, and a velocity error per axis."""

    arg_lat0_deg: float = 0.0
    raan_deg: float = 0.0
    altitude_km: float = 0.0
    inclination_deg: float = 0.0
    velocity_mps: float = 0.0

    def __post_init__(self):
        for name, value in vars(self).items():
            if not (value >= 0 and math.isfinite(value)):
                raise ValueError(f"task.dispersions.{name}={value!r}: expected a finite sigma >= 0")

    @property
    def none(self) -> bool:
        return not any(vars(self).values())

    def draw(self, nominal: dict, rng: np.random.Generator) -> dict:
        """truth_orbit's keyword arguments for one realization: the nominal ones plus drawn offsets."""
        out = dict(nominal)
        for key in ("arg_lat0_deg", "raan_deg", "altitude_km", "inclination_deg"):
            sigma = getattr(self, key)
            out[key] = float(nominal.get(key, 0.0)) + (float(rng.normal(0.0, sigma)) if sigma else 0.0)
        if self.velocity_mps:
            out["delta_v_mps"] = rng.normal(0.0, self.velocity_mps, 3).tolist()
        return out


@dataclass
class Spread:
    """Where over the region the truths fly: uniform offsets [low, high] of the start's along-track phase and
    node (deg) around the nominal trajectory, drawn before the Gaussian dispersions.

    Why: what the filter's gravity model leaves out of the truth's is nearly constant over one 500 s arc
    and changes from arc to arc (`python -m trn.nav.gravity`). Truths a few dispersion sigmas apart all fly the
    same pull, so their trials average over one realization of the field -- a bias they share, which no
    zero-mean prior describes and which the ensemble's NEES then reports as overconfidence. Spread over the
    region, each truth draws its own pull, as the filter's Gauss-Markov prior (fitted over the same spread:
    `trn.sim.setup.acceleration_model`) assumes. Null or [0, 0]: the old, shared-pull ensemble."""

    arg_lat0_deg: tuple[float, float] = (0.0, 0.0)
    raan_deg: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self):
        for name in ("arg_lat0_deg", "raan_deg"):
            value = getattr(self, name)
            try:  # a list, a tuple or the config's ListConfig
                pair = tuple(float(v) for v in value)
            except (TypeError, ValueError):
                pair = ()
            if len(pair) != 2 or not all(math.isfinite(v) for v in pair) or pair[0] > pair[1]:
                raise ValueError(f"task.spread.{name}={value!r}: expected [low, high] offsets in deg, low <= high")
            setattr(self, name, pair)

    @property
    def none(self) -> bool:
        return all(lo == hi == 0.0 for lo, hi in (self.arg_lat0_deg, self.raan_deg))

    def draw(self, nominal: dict, rng: np.random.Generator) -> dict:
        out = dict(nominal)
        for key in ("arg_lat0_deg", "raan_deg"):
            lo, hi = getattr(self, key)
            if lo or hi:
                out[key] = float(nominal.get(key, 0.0)) + float(rng.uniform(lo, hi))
        return out


# -- attitude knowledge ------------------------------------------------------------------------------
def small_rotation(phi: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of rotation vectors phi (..., 3) (Rodrigues' formula)."""
    phi = np.asarray(phi, dtype=float)
    angle = np.linalg.norm(phi, axis=-1, keepdims=True)
    axis = np.divide(phi, angle, out=np.zeros_like(phi), where=angle > 0)
    K = np.zeros(phi.shape[:-1] + (3, 3))
    K[..., 0, 1], K[..., 0, 2], K[..., 1, 2] = -axis[..., 2], axis[..., 1], -axis[..., 0]
    K = K - np.swapaxes(K, -1, -2)
    s, c = np.sin(angle)[..., None], np.cos(angle)[..., None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


@dataclass
class AttitudeError:
    """The camera attitude the filter is told (pinhole) or the pointing of the patch (orthographic) differs
    from the truth by a white star-tracker noise per frame (`noise_arcsec`: about the camera x, y and the
    boresight, 1 sigma) composed with a camera-to-tracker misalignment fixed for the realization
    (`misalignment_arcsec` per axis, 1 sigma)."""

    noise_arcsec: tuple[float, float, float] = (6.0, 6.0, 40.0)
    misalignment_arcsec: float = 82.5

    def __post_init__(self):
        self.noise_arcsec = tuple(float(v) for v in self.noise_arcsec)
        if len(self.noise_arcsec) != 3 or min(self.noise_arcsec) < 0 or self.misalignment_arcsec < 0:
            raise ValueError(
                "task.attitude_error: noise_arcsec needs three sigmas >= 0 (x, y, boresight) and "
                f"misalignment_arcsec a sigma >= 0; got {self.noise_arcsec}, {self.misalignment_arcsec}"
            )

    @property
    def sigma_arcsec(self) -> float:
        """The cross-boresight 1-sigma of the total error (noise and misalignment), the headline number."""
        return float(math.hypot(self.noise_arcsec[0], self.misalignment_arcsec))

    def draw(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """Rotation vectors (n, 3) in camera axes (rad): the fixed misalignment plus each frame's noise."""
        fixed = rng.normal(0.0, self.misalignment_arcsec, 3)
        noise = rng.normal(0.0, 1.0, (n, 3)) * np.asarray(self.noise_arcsec)
        return (fixed[None] + noise) * ARCSEC


def perturbed_attitudes(camera: Camera, r: np.ndarray, phi: np.ndarray) -> tuple[list[Pose], np.ndarray]:
    """(render poses, attitudes the filter is told) along true positions r (n, 3) with pointing errors phi.

    - pinhole (`attitude=known`): the image is taken nadir at the truth; the filter is told C = dC C_true;
    - orthographic (`attitude=nadir`): the filter assumes a nadir patch, and the image is the patch the
      camera actually pointed at: a tilt e of the boresight from altitude h moves the patch centre by h e on
      the ground, i.e. turns the patch about the Moon's centre by h e / R (about the boresight: e itself).
    """
    true = [nadir_pose(rk) for rk in r]
    if isinstance(camera, OrthoCamera):
        h = np.linalg.norm(r, axis=1) - camera.radius
        scale = np.stack([h / camera.radius, h / camera.radius, np.ones(len(r))], axis=1)
        dC = small_rotation(phi * scale)
        poses = [Pose(r=p.r, C=d @ p.C) for p, d in zip(true, dC, strict=True)]
        return poses, np.stack([p.C for p in true])
    dC = small_rotation(phi)
    return true, np.stack([d @ p.C for p, d in zip(true, dC, strict=True)])


# -- the catalog the filter uses ---------------------------------------------------------------------
@dataclass
class CatalogError:
    """Errors of the catalog the filter matches against, relative to the world's craters: each crater's
    centre moved by N(0, position_sigma_m) per horizontal axis, its diameter by N(0, diameter_sigma_m).
    Where the catalog has its own per-crater uncertainty columns (Robbins 2018: LAT_CIRC_SD_IMG etc., read
    by the loader as `position_sd_m` / `diameter_sd_m`), those are used instead."""

    position_sigma_m: float = 100.0
    diameter_sigma_m: float = 100.0

    def __post_init__(self):
        if self.position_sigma_m < 0 or self.diameter_sigma_m < 0:
            raise ValueError(f"task.catalog_error: sigmas must be >= 0, got {self}")

    def perturb(self, catalog: pd.DataFrame, rng: np.random.Generator, radius: float, rows=None) -> pd.DataFrame:
        """The catalog with its errors drawn. rows: a boolean mask of the craters to move (default all); the
        draws depend on those rows alone, the others keep their true values."""
        if rows is not None:
            rows = np.asarray(rows, bool)
            if rows.shape != (len(catalog),):
                raise ValueError(
                    f"CatalogError.perturb: rows must be a mask of {len(catalog)} craters, not {rows.shape}"
                )
            out, moved = catalog.copy(), self.perturb(catalog[rows], rng, radius)
            for col in ("lat", "lon", "diameter_km"):
                out.loc[rows, col] = moved[col].to_numpy()
            return out
        n = len(catalog)
        pos = (
            catalog["position_sd_m"].to_numpy(float)
            if "position_sd_m" in catalog
            else np.full(n, self.position_sigma_m)
        )
        dia = (
            catalog["diameter_sd_m"].to_numpy(float)
            if "diameter_sd_m" in catalog
            else np.full(n, self.diameter_sigma_m)
        )
        north, east = rng.normal(size=n) * pos, rng.normal(size=n) * pos
        lat = np.radians(catalog["lat"].to_numpy(float))
        out = catalog.copy()
        out["lat"] = catalog["lat"] + np.degrees(north / radius)
        out["lon"] = catalog["lon"] + np.degrees(east / (radius * np.maximum(np.cos(lat), 1e-6)))
        d_km = catalog["diameter_km"].to_numpy(float) + rng.normal(size=n) * dia / 1e3
        out["diameter_km"] = np.maximum(d_km, 0.05 * catalog["diameter_km"].to_numpy(float))
        return out


# -- the camera model the filter uses ----------------------------------------------------------------
@dataclass
class IntrinsicsError:
    """The filter's camera differs from the true one by a relative scale error N(0, scale_sigma): the
    focal length (pinhole) or the ground sample distance (orthographic patch)."""

    scale_sigma: float = 1.0e-4

    def perturb(self, camera: Camera, rng: np.random.Generator) -> Camera:
        s = 1.0 + float(rng.normal(0.0, self.scale_sigma)) if self.scale_sigma else 1.0
        out = copy.copy(camera)
        if isinstance(camera, PinholeCamera):
            out.f = camera.f * s
        elif isinstance(camera, OrthoCamera):
            out.gsd = camera.gsd * s
            out._grid = None
        return out


@dataclass
class TruthModel:
    """Everything a realization draws (task.dispersions / attitude_error / catalog_error / intrinsics_error);
    an error set to null in the config is off."""

    dispersions: Dispersions = field(default_factory=Dispersions)
    spread: Spread = field(default_factory=Spread)
    attitude: AttitudeError | None = field(default_factory=AttitudeError)
    catalog: CatalogError | None = field(default_factory=CatalogError)
    intrinsics: IntrinsicsError | None = field(default_factory=IntrinsicsError)

    @classmethod
    def from_config(cls, dispersions: dict | None, attitude_error: dict | None, catalog_error: dict | None,
                    intrinsics_error: dict | None, spread: dict | None = None) -> TruthModel:  # fmt: skip
        return cls(Dispersions(**(dispersions or {})), Spread(**(spread or {})),
                   AttitudeError(**attitude_error) if attitude_error is not None else None,
                   CatalogError(**catalog_error) if catalog_error is not None else None,
                   IntrinsicsError(**intrinsics_error) if intrinsics_error is not None else None)  # fmt: skip

    @property
    def fixed(self) -> bool:
        """Every truth is the nominal trajectory itself (no spread, no dispersion)."""
        return self.dispersions.none and self.spread.none

    def draw_truth(self, nominal: dict, seed: int, j: int) -> dict:
        """Truth j's trajectory keywords: the spread (its own stream, so the dispersions' draws are those of a
        run without one), then the dispersions. A fixed model's truths are the nominal."""
        if self.fixed:
            return dict(nominal)
        spread = self.spread.draw(nominal, rng_for(seed, SPREAD_STREAM, j))
        return self.dispersions.draw(spread, rng_for(seed, TRUTH_STREAM, j))

    def planning_arcs(self, nominal: dict, seed: int, n: int) -> list[dict]:
        """The nominal and n - 1 trajectories drawn like the truths but from their own stream: the arcs a
        mission planner fits the filter's models over (the distribution of the truths, not the truths)."""
        if self.fixed:
            return [dict(nominal)]
        return [dict(nominal)] + [
            self.dispersions.draw(self.spread.draw(nominal, rng_for(seed, PLAN_STREAM, 2 * j)),
                                  rng_for(seed, PLAN_STREAM, 2 * j + 1)) for j in range(n - 1)]  # fmt: skip

    def summary(self) -> dict[str, float]:
        """The magnitudes every Monte Carlo's metrics.json reports."""
        return {
            "attitude_sigma_arcsec": self.attitude.sigma_arcsec if self.attitude else 0.0,
            "catalog_sigma_m": self.catalog.position_sigma_m if self.catalog else 0.0,
            "intrinsics_scale_sigma": self.intrinsics.scale_sigma if self.intrinsics else 0.0,
            "spread_arg_lat0_width_deg": float(self.spread.arg_lat0_deg[1] - self.spread.arg_lat0_deg[0]),
            "spread_raan_width_deg": float(self.spread.raan_deg[1] - self.spread.raan_deg[0]),
        }

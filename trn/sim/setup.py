"""A Monte Carlo built from the config: the truth trajectory, the measurement source (in `cnn` mode the
rendered frames through the detector, once, cached), the catalog near the track, the filter, and the
Cramer-Rao bound for the same geometry. Used by `task=monte_carlo`, `task=fault_matrix` and the bench."""

from __future__ import annotations

import hashlib
import logging
import time
from pathlib import Path

import numpy as np
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from trn.data.cache import config_hash, file_digest
from trn.data.catalog.index import CraterIndex
from trn.data.dataset_folder import read_dataset
from trn.data.splits import dataset_folder
from trn.geo.cameras import nadir_pose
from trn.geo.constants import GM_MOON, OMEGA_MOON
from trn.nav import dynamics
from trn.sim import summary
from trn.sim.bound import simulated_system_bound
from trn.sim.montecarlo import InitialError, MonteCarlo
from trn.sim.sources import truth_in_view

log = logging.getLogger(__name__)

#: The keys of `task` (task=monte_carlo and those built on it) that decide the trials' set-up.
SETUP_KEYS = ("seed", "frames", "initial_error", "altimeter_sigma_m")


def _pick(node) -> object:
    return OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node


def code_digest() -> str:
    """Hash of the code that decides a trial's numbers (filter, matchers, sources, dynamics): cached
    trials are reused only by the code that made them."""
    import trn

    root = Path(trn.__file__).parent
    h = hashlib.sha256()
    for sub in ("nav", "match", "sim", "geo", "detect/detectors.py"):
        for f in sorted((root / sub).rglob("*.py")) if (root / sub).is_dir() else [root / sub]:
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def truth_states(frames: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """[v, r] per frame, times, and the true nadir attitudes."""
    r = frames[["x", "y", "z"]].to_numpy(float)
    v = frames[["vx", "vy", "vz"]].to_numpy(float)
    C = np.stack([nadir_pose(rk).C for rk in r])
    return np.hstack([v, r]), frames["t"].to_numpy(float), C


def restrict_catalog(index: CraterIndex, camera, r: np.ndarray, min_diameter_px: float, margin: float = 1.6):
    """The craters a filter could ever look for along this trajectory (a wide cone around every frame,
    large enough to be seen): a small catalog to ship to the worker processes."""
    keep = np.zeros(len(index), bool)
    ppm = 0.0
    for rk in r[:: max(1, len(r) // 200)].tolist() + [r[-1].tolist()]:
        pose = nadir_pose(np.asarray(rk))
        center, angle = camera.footprint_radius(pose)
        keep[index.query_cone(center, angle * margin)] = True
        ppm = max(ppm, float(camera.pixels_per_metre(pose, (center * index.radius)[None])[0]))
    keep &= index.diameter_m * ppm >= 0.5 * min_diameter_px
    return CraterIndex(index.catalog[keep].reset_index(drop=True), index.radius)


def cnn_detections(cfg: DictConfig, folder: Path, frames: pd.DataFrame) -> list[pd.DataFrame]:
    """The detector on every rendered trajectory frame, cached beside the frames (keyed by the detector's
    config and the checkpoint's bytes): trials and re-runs reuse it."""
    import cv2

    det_cfg = _pick(cfg.detector)
    key = {"detector": det_cfg}
    if "checkpoint" in det_cfg:
        key["checkpoint_sha256"] = file_digest(Path(det_cfg["checkpoint"]))
    path = folder / f"detections-{config_hash(key)}.parquet"
    if path.exists():
        table = pd.read_parquet(path)
    else:
        detector = instantiate(cfg.detector)
        images = [cv2.imread(str(folder / p), cv2.IMREAD_GRAYSCALE) for p in frames["image"]]
        log.info("detecting craters on %d trajectory frames (once; cached in %s)", len(images), path)
        start = time.perf_counter()
        dets = detector.detect(images, None)
        log.info("detector: %.1f images/s", len(images) / (time.perf_counter() - start))
        table = pd.concat([d.assign(frame=int(f)) for d, f in zip(dets, frames["frame"], strict=True)],
                          ignore_index=True)  # fmt: skip
        tmp = path.with_suffix(".tmp")
        table.to_parquet(tmp, index=False)
        tmp.replace(path)
    return [table[table["frame"] == f].drop(columns="frame").reset_index(drop=True) for f in frames["frame"]]


def setup_of(task: DictConfig) -> dict:
    """The set-up arguments of `build_monte_carlo` from a task's config (task=monte_carlo and those built on
    it: fault_matrix, the bench)."""
    return {k: _pick(task[k]) for k in SETUP_KEYS}


def trial_folder(cfg: DictConfig, setup: dict, name: str) -> Path:
    """The cache folder of a Monte Carlo's trials: keyed by everything that decides them (and the code)."""
    key = {k: _pick(cfg[k]) for k in ("camera", "catalog", "filter", "matcher", "measurement")}
    key["trajectory"] = _pick(cfg.data.datasets.trajectory)
    key["code"] = code_digest()
    key["task"] = {k: _pick(setup[k]) for k in SETUP_KEYS}
    if instantiate(cfg.measurement).needs_images:
        key["detector"] = _pick(cfg.detector)
        key["map"] = _pick(cfg.map)
    return Path(cfg.paths.cache_dir) / "mc" / f"{name}-{config_hash(key)}"


def build_monte_carlo(
    cfg: DictConfig,
    seed: int,
    frames: int | None,
    initial_error: dict,
    altimeter_sigma_m: float | None,
    navigator_cls=None,
    error_correlation_time_s: float | None = None,
) -> tuple[MonteCarlo, pd.DataFrame]:
    """Everything a Monte Carlo needs from the config groups and the task's set-up (trial i draws from the
    generator seeded [seed, i]; only the first `frames` frames; the initial error; the altimeter, None for
    none; error_correlation_time_s adds the AR(1)-error bound): the truth, the measurement source
    (rendered and detected once if it needs images), the catalog
    near the track, the filter; and the Cramer-Rao bound for the same geometry. Returns (monte_carlo,
    bound curves per frame)."""
    camera = instantiate(cfg.camera)
    source = instantiate(cfg.measurement)
    if source.needs_images:  # render the truth frames once (cached), detect once (cached)
        folder, _ = dataset_folder(cfg, "trajectory")
        traj, _ = read_dataset(folder)
    else:
        traj = instantiate(cfg.data.datasets.trajectory)
    if frames:
        traj = traj.iloc[: int(frames)].reset_index(drop=True)
    x_true, t, C = truth_states(traj)
    dts = np.diff(t)
    if len(dts) and not np.allclose(dts, dts[0]):
        raise ValueError("data.datasets.trajectory: the filter expects a constant time step")
    dt = float(dts[0]) if len(dts) else 1.0

    full = CraterIndex(instantiate(cfg.catalog))
    min_d = float(min(cfg.filter.min_diameter_px, source.min_diameter_px))
    index = restrict_catalog(full, camera, x_true[:, 3:], min_d)
    log.info("catalog: %d craters, %d near the trajectory", len(full), len(index))
    truth = truth_in_view(index, camera, x_true[:, 3:])
    source.prepare(truth, cnn_detections(cfg, folder, traj) if source.needs_images else None)

    matcher = instantiate(cfg.matcher)
    filt = instantiate(cfg.filter)  # a partial: the settings; the rest is known only here
    nav = (navigator_cls or filt.func)(*filt.args, **filt.keywords, camera=camera, index=index, matcher=matcher,
                                       dt=dt, altimeter_sigma_m=altimeter_sigma_m)  # fmt: skip
    init = InitialError(**_pick(initial_error))
    mc = MonteCarlo(nav, source, x_true, t, C, init, altimeter_sigma_m, int(seed))

    # The bound of the simulated system (truth dynamics, no process noise, the craters in view at the truth).
    truth_cfg = cfg.data.datasets.trajectory
    omega = OMEGA_MOON if truth_cfg.get("moon_rotation", True) else 0.0
    mu = float(truth_cfg.get("mu", GM_MOON))
    Phi = dynamics.truth_transition(x_true, dt, mu, omega)
    sigma_true = float(source.sigma_px)
    bound = summary.bound_curves(simulated_system_bound(mc, sigma_true, omega, mu=mu, transitions=Phi), x_true)
    if error_correlation_time_s:  # the correlated-error version: AR(1) pixel errors of this correlation time
        rho = float(np.exp(-dt / float(error_correlation_time_s)))
        B = simulated_system_bound(mc, sigma_true, omega, rho=rho, mu=mu, transitions=Phi)
        bound = pd.concat([bound, summary.bound_curves(B, x_true, prefix="pcrb_corr")], axis=1)
    return mc, bound

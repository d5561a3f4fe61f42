"""``+experiment=mc_5km`` / ``mc_1km_500`` / ...: the navigation Monte Carlo of the paper's Section IV.

Truth trajectory (`data.datasets.trajectory`) -> measurement source (`measurement=cnn`: the rendered
frames through the detector, once; `measurement=simulated`: truth + noise) -> N filter trials (`filter`,
`matcher`) -> per-frame statistics, the Cramer-Rao bound, figures, and a summary beside the paper's claims.
"""

from __future__ import annotations

import hashlib
import json
import logging
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from hydra.core.hydra_config import HydraConfig  # noqa: E402
from hydra.utils import instantiate  # noqa: E402
from omegaconf import DictConfig, OmegaConf  # noqa: E402

from trn.data.cache import config_hash, file_digest  # noqa: E402
from trn.data.catalog.index import CraterIndex  # noqa: E402
from trn.data.dataset_folder import read_dataset  # noqa: E402
from trn.geo.cameras import nadir_pose  # noqa: E402
from trn.geo.constants import GM_MOON, OMEGA_MOON  # noqa: E402
from trn.nav import dynamics  # noqa: E402
from trn.sim import summary  # noqa: E402
from trn.sim.bound import simulated_system_bound  # noqa: E402
from trn.sim.montecarlo import InitialError, MonteCarlo, run_trials  # noqa: E402
from trn.sim.sources import truth_in_view  # noqa: E402
from trn.tasks.make_datasets import dataset_folder  # noqa: E402

log = logging.getLogger(__name__)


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


def _trial_folder(cfg: DictConfig, frames_cfg, name: str) -> Path:
    key = {k: _pick(cfg[k]) for k in ("camera", "catalog", "filter", "matcher", "measurement")}
    key["trajectory"] = frames_cfg
    key["code"] = code_digest()
    key["task"] = {k: _pick(cfg.task[k]) for k in ("seed", "frames", "initial_error", "altimeter_sigma_m")}
    if cfg.measurement.get("_target_", "").endswith("CnnSource"):
        key["detector"] = _pick(cfg.detector)
        key["map"] = _pick(cfg.map)
    return Path(cfg.paths.cache_dir) / "mc" / f"{name}-{config_hash(key)}"


def _print_table(metrics: dict, paper: dict) -> pd.DataFrame:
    rows = [
        ("initial 3D position error (m, mean)", "initial_pos_mean_m"),
        ("final 3D position error (m, mean)", "final_pos_mean_m"),
        ("final 3D position error (m, RMS)", "final_pos_rms_m"),
        ("steady-state 3D position error (m, mean)", "steady_pos_mean_m"),
        ("final horizontal error (m, mean)", "final_horiz_mean_m"),
        ("final altitude error (m, mean |.|)", "final_alt_mean_m"),
        ("final velocity error (m/s, mean)", "final_vel_mean_mps"),
        ("steady-state velocity error (m/s, mean)", "steady_vel_mean_mps"),
        ("PCRB steady-state 3D position (m), white errors", "pcrb_steady_pos_m"),
        ("PCRB steady-state 3D position (m), AR(1) errors", "pcrb_correlated_steady_pos_m"),
        ("converged runs (fraction)", "converged_fraction"),
        ("NEES inside 95% band (fraction of frames)", "nees_in_band_fraction"),
        ("3D error inside the filter's 3 sigma (fraction of trial-frames)", "inside_3sigma_fraction"),
        ("matches used per frame", "matches_per_frame"),
        ("correct matches (fraction)", "correct_match_fraction"),
    ]
    table = pd.DataFrame(
        [(label, metrics[key], str(paper.get(key, ""))) for label, key in rows if key in metrics],
        columns=["quantity", "trn", "paper"],
    )
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}" if abs(v) < 10 else f"{v:.1f}"))
    return table


def build_monte_carlo(cfg: DictConfig, navigator_cls=None) -> tuple[MonteCarlo, pd.DataFrame]:
    """Everything a Monte Carlo needs from the config: the truth, the measurement source (rendered and
    detected once in `cnn` mode), the catalog near the track, the filter; and the Cramer-Rao bound for
    the same geometry. Returns (monte_carlo, bound curves per frame)."""
    task = cfg.task
    altimeter_sigma_m = task.altimeter_sigma_m
    camera = instantiate(cfg.camera)
    source = instantiate(cfg.measurement)
    if source.kind == "cnn":  # render the truth frames once (cached), detect once (cached)
        folder, _ = dataset_folder(cfg, "trajectory")
        traj, _ = read_dataset(folder)
    else:
        traj = instantiate(cfg.data.datasets.trajectory)
    if task.frames:
        traj = traj.iloc[: int(task.frames)].reset_index(drop=True)
    x_true, t, C = truth_states(traj)
    dts = np.diff(t)
    if len(dts) and not np.allclose(dts, dts[0]):
        raise ValueError("data.datasets.trajectory: the filter expects a constant time step")
    dt = float(dts[0]) if len(dts) else 1.0

    full = CraterIndex(instantiate(cfg.catalog))
    min_d = float(min(cfg.filter.min_diameter_px, source.min_diameter_px))
    index = restrict_catalog(full, camera, x_true[:, 3:], min_d)
    log.info("catalog: %d craters, %d near the trajectory", len(full), len(index))
    if source.kind == "cnn":
        source.set_detections(cnn_detections(cfg, folder, traj), truth_in_view(index, camera, x_true[:, 3:]))
    else:
        source.prepare(index, camera, x_true[:, 3:])

    matcher = instantiate(cfg.matcher)
    filt = instantiate(cfg.filter)  # a partial: the settings; the rest is known only here
    nav = (navigator_cls or filt.func)(*filt.args, **filt.keywords, camera=camera, index=index, matcher=matcher,
                                       dt=dt, altimeter_sigma_m=altimeter_sigma_m)  # fmt: skip
    init = InitialError(**_pick(task.initial_error))
    mc = MonteCarlo(nav, source, x_true, t, C, init, altimeter_sigma_m, int(task.seed))

    # The bound of the simulated system (truth dynamics, no process noise, the craters in view at the truth).
    truth_cfg = cfg.data.datasets.trajectory
    omega = OMEGA_MOON if truth_cfg.get("moon_rotation", True) else 0.0
    mu = float(truth_cfg.get("mu", GM_MOON))
    Phi = dynamics.truth_transition(x_true, dt, mu, omega)
    sigma_true = float(source.sigma_px)
    bound = summary.bound_curves(simulated_system_bound(mc, sigma_true, omega, mu=mu, transitions=Phi), x_true)
    tau = task.get("error_correlation_time_s")
    if tau:  # the correlated-error version: AR(1) pixel errors of this correlation time
        B = simulated_system_bound(mc, sigma_true, omega, rho=float(np.exp(-dt / float(tau))), mu=mu, transitions=Phi)
        bound = pd.concat([bound, summary.bound_curves(B, x_true, prefix="pcrb_corr")], axis=1)
    return mc, bound


def run(cfg: DictConfig, tracker, n_trials: int = 50, n_jobs: int = -1, seed: int = 0, frames: int | None = None,
        initial_error: dict | None = None, altimeter_sigma_m: float | None = 1.0, steady_fraction: float = 0.2,
        converged_m: float = 500.0, publish_dir: str | None = None, paper: dict | None = None,
        progress: bool = True, error_correlation_time_s: float | None = None) -> dict[str, float]:  # fmt: skip
    # seed, frames, initial_error, altimeter_sigma_m, error_correlation_time_s: read from cfg.task by build_monte_carlo.
    name = str(cfg.get("name", "monte_carlo"))
    mc, bound = build_monte_carlo(cfg)
    source, matcher, traj_frames = mc.source, mc.navigator.matcher, len(mc.x_true)
    frames_cfg = _pick(cfg.data.datasets.trajectory)
    folder_trials = _trial_folder(cfg, frames_cfg, name)
    start = time.perf_counter()
    table, ran = run_trials(mc, int(n_trials), folder_trials, n_jobs, progress)
    seconds = time.perf_counter() - start
    stats = pd.concat([summary.per_frame(table), bound], axis=1)
    metrics = summary.summarize(table, stats, steady_fraction, converged_m)
    metrics["trials_run"] = float(ran)
    metrics["mc_seconds"] = seconds
    if ran:
        metrics["trials_per_s"] = ran / seconds
    print(f"\n{name}: {int(n_trials)} trials x {traj_frames} frames, measurement={source.kind}, "
          f"matcher={type(matcher).__name__}, altimeter={'off' if not altimeter_sigma_m else f'{altimeter_sigma_m} m'}"
          f"  ({ran} run now in {seconds:.1f} s, {int(n_trials) - ran} reused from {folder_trials})")  # fmt: skip
    table_summary = _print_table(metrics, dict(paper or {}))

    figs = {"errors.png": summary.error_figure(table, stats, name),
            "consistency.png": summary.consistency_figure(stats, int(n_trials), name)}  # fmt: skip
    out = Path(HydraConfig.get().runtime.output_dir) if HydraConfig.initialized() else Path.cwd()
    stats.to_csv(out / "per_frame.csv", index=False)
    table_summary.to_csv(out / "summary.csv", index=False)
    tracker.log_artifact(out / "per_frame.csv")
    tracker.log_artifact(out / "summary.csv")
    for fname, fig in figs.items():
        tracker.log_figure(fig, fname)
    if publish_dir:  # the experiment's folder in the repo: figures and tables a README can cite
        pub = Path(publish_dir)
        pub.mkdir(parents=True, exist_ok=True)
        for fname, fig in figs.items():
            fig.savefig(pub / fname, dpi=110)
        table_summary.to_csv(pub / "summary.csv", index=False)
        (pub / "metrics.json").write_text(json.dumps(metrics, indent=2, sort_keys=True) + "\n")
        tracker.set_tags({"trn.published": "1", "trn.publish_dir": str(pub)})
    for fig in figs.values():
        plt.close(fig)
    return metrics

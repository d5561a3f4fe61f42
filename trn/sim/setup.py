"""A Monte Carlo built from the config: its truths (trajectories drawn from the dispersions, with attitude,
catalog and intrinsics errors: `trn.sim.truths`), each with its measurement source (in `cnn` mode its frames
rendered in memory and detected in batches, cached per truth), the catalog near the tracks, the filter, and
the Cramer-Rao bound for the same geometry. Used by `task=monte_carlo`, `task=fault_matrix` and the bench."""

from __future__ import annotations

import copy
import hashlib
import logging
import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf
from tqdm import tqdm

from trn.atomic import atomic_write
from trn.data.cache import config_hash, file_digest
from trn.data.catalog.index import CraterIndex
from trn.eval.correlation import along_sources
from trn.geo.cameras import nadir_pose
from trn.geo.constants import GM_MOON, OMEGA_MOON, R_MOON
from trn.nav import dynamics
from trn.sim import summary
from trn.sim.bound import crater_state_bound, simulated_system_bound
from trn.sim.montecarlo import InitialError, MonteCarlo, Truth, pool_map
from trn.sim.sources import truth_in_view
from trn.sim.truths import (
    ARCSEC,
    ATTITUDE_STREAM,
    CATALOG_STREAM,
    INTRINSICS_STREAM,
    TruthModel,
    perturbed_attitudes,
    rng_for,
)

log = logging.getLogger(__name__)

#: The keys of `task` (task=monte_carlo and those built on it) that decide the trials' set-up.
SETUP_KEYS = ("seed", "frames", "initial_error", "altimeter_sigma_m", "realizations", "dispersions", "attitude_error",
              "catalog_error", "intrinsics_error", "spread")  # fmt: skip
#: Planned arcs (the nominal and this many less one drawn like the truths) the Gauss-Markov acceleration model is
#: fitted over when the truths spread over a region.
PLAN_ARCS = 24
#: Bump when the render + detect path changes what it produces: the cached detections are keyed by it (the
#: Monte Carlo's here, characterize's in trn.tasks.characterize), their code is not.
#: 2: the rim-circle search's lighter refinement grids (trn.detect.peaks.circle_fit_on_rim, 2026-12-24).
RENDER_VERSION = 2


def _pick(node) -> object:
    return OmegaConf.to_container(node, resolve=True) if OmegaConf.is_config(node) else node


def code_digest() -> str:
    """Hash of the code that decides a trial's numbers (filter, matchers, sources, dynamics, the error fits
    that set the filter's `auto` noise): cached trials are reused only by the code that made them."""
    import trn

    root = Path(trn.__file__).parent
    h = hashlib.sha256()
    for sub in ("nav", "match", "sim", "geo", "detect/detectors.py", "eval/correlation.py"):  # the last fits R
        for f in sorted((root / sub).rglob("*.py")) if (root / sub).is_dir() else [root / sub]:
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


def truth_states(frames: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """[v, r] per frame, times, and the true nadir attitudes."""
    r = frames[["x", "y", "z"]].to_numpy(float)
    v = frames[["vx", "vy", "vz"]].to_numpy(float)
    C = np.stack([nadir_pose(rk).C for rk in r])
    return np.hstack([v, r]), frames["t"].to_numpy(float), C


def restrict_catalog(
    index: CraterIndex, camera, tracks: list[np.ndarray], min_diameter_px: float, margin: float = 1.6
) -> tuple[CraterIndex, list[np.ndarray]]:
    """The craters a filter could ever look for along these trajectories (positions r, one array per truth: a
    wide cone around every frame, large enough to be seen): a small catalog to ship to the worker processes,
    and per truth the mask over it of the craters near its own track. Each track is sampled on its own: one
    sampling of the tracks end to end left whole truths unsampled when there are many (500 truths: 5 % of a
    truth's craters missing on average, 42 % at worst)."""
    near = [near_trajectory(index, camera, r, min_diameter_px, margin) for r in tracks]
    keep = np.logical_or.reduce(near)
    return CraterIndex(index.catalog[keep].reset_index(drop=True), index.radius), [m[keep] for m in near]


def near_trajectory(index: CraterIndex, camera, r: np.ndarray, min_diameter_px: float, margin: float = 1.6):
    """A boolean mask over `index`: the craters `restrict_catalog` keeps for the positions r."""
    keep = np.zeros(len(index), bool)
    ppm = 0.0
    for rk in r[:: max(1, len(r) // 200)].tolist() + [r[-1].tolist()]:
        pose = nadir_pose(np.asarray(rk))
        center, angle = camera.footprint_radius(pose)
        keep[index.query_cone(center, angle * margin)] = True
        ppm = max(ppm, float(camera.pixels_per_metre(pose, (center * index.radius)[None])[0]))
    return keep & (index.diameter_m * ppm >= 0.5 * min_diameter_px)


def render_key(map_cfg) -> object:
    """A map config as what its images depend on: a world's catalog listing (`world.listing`) decides which
    drawn craters the catalog lists, not one pixel of a tile, so it is left out -- wherever the world sits (a
    sensed map holds it in its `source`)."""
    return _without_listing(_pick(map_cfg))


def _without_listing(node: object) -> object:
    if not isinstance(node, dict):
        return node
    out = {k: _without_listing(v) for k, v in node.items()}
    if isinstance(out.get("world"), dict):
        out["world"] = {k: v for k, v in out["world"].items() if k != "listing"}
    return out


#: Detector settings that change how fast it runs, not what it finds, and its lean calibration (applied to the
#: detections after their cache, `lean_correction`): left out of the cache keys.
UNCACHED_SETTINGS = ("batch_size", "lean")


def detector_key(detector_cfg) -> dict:
    """A detector's config as the caches of its detections key it: without UNCACHED_SETTINGS (also in a wrapped
    detector's), so a faster batch reuses what a slower one detected, nor the default `precision` (what a config
    without the key detected)."""
    from trn.detect.detectors import DEFAULT_PRECISION

    det = _pick(detector_cfg)
    if not isinstance(det, dict):
        return det
    return {k: detector_key(v) if k == "detector" else v for k, v in det.items()
            if k not in UNCACHED_SETTINGS and not (k == "precision" and v == DEFAULT_PRECISION)}  # fmt: skip


def _detections_key(cfg: DictConfig, truth: dict, phi: np.ndarray) -> dict:
    det_cfg = detector_key(cfg.detector)
    key = {"detector": det_cfg, "truth": truth, "camera": _pick(cfg.camera), "map": render_key(cfg.map),
           "normalize": _pick(cfg.data.normalize), "pointing": hashlib.sha256(phi.tobytes()).hexdigest()[:16],
           "render": RENDER_VERSION}  # fmt: skip
    return {**key, **detector_files_key(det_cfg)}


def detector_files_key(det_cfg: dict) -> dict:
    """The content hashes of the files a detector's config names (its checkpoint, its int8 copy, its verifier), so
    that detections cached with one file are not reused with another of the same name."""
    key = {}
    if isinstance(det_cfg, dict) and isinstance(det_cfg.get("detector"), dict):  # a pyramid: the one it wraps
        key.update(detector_files_key(det_cfg["detector"]))
    if not isinstance(det_cfg, dict) or "checkpoint" not in det_cfg:
        return key
    key["checkpoint_sha256"] = file_digest(Path(det_cfg["checkpoint"]))
    if det_cfg.get("precision") == "int8":  # its int8 network is a file of its own (make quantize)
        from trn.detect.quantize import int8_path

        int8 = int8_path(det_cfg["checkpoint"])
        key["int8_sha256"] = file_digest(int8) if int8.is_file() else None  # absent: the load says so
    verifier = det_cfg.get("verifier") or {}
    if verifier.get("path"):
        path = Path(verifier["path"])
        key["verifier_sha256"] = file_digest(path) if path.is_file() else None  # absent: the load says so
    return key


def lean_correction(cfg: DictConfig):
    """The detector's lean calibration (`detector.lean`, trn.eval.lean.LeanCalibration) at the map's sun, as a
    correction of one frame's detections; None when the detector has none -- or, with a warning, when it does not
    hold here: a map with no sun direction to correct at (the WAC-like mosaic's baked-in light), or a sun
    elevation other than the one it was measured at. Another detector's calibration is refused, naming the file."""
    det = _pick(cfg.detector)
    path = det.get("lean") if isinstance(det, dict) else None
    if not path:
        return None
    from trn.eval.lean import detector_identity, load_lean

    lean = load_lean(path)
    lean.check(path, detector_identity(det))
    azimuth = OmegaConf.select(cfg, "map.source.sun_azimuth_deg")
    elevation = OmegaConf.select(cfg, "map.source.sun_elevation_deg")
    if azimuth is None or elevation is None:
        where = OmegaConf.select(cfg, "map._target_")
        log.warning("detector.lean=%s not applied: the map (%s) has no map.source.sun_azimuth_deg and "
                    "sun_elevation_deg to correct the lean at", path, where)  # fmt: skip
        return None
    if not lean.holds_at(float(elevation)):
        log.warning("detector.lean=%s not applied: measured with the sun at %g deg elevation, the map's is %g "
                    "(refit it there: `python -m trn.run +experiment=fit_lean map.source.sun_elevation_deg=%g`)",
                    path, lean.sun_elevation_deg, float(elevation), float(elevation))  # fmt: skip
        return None
    log.info("detections corrected for the detector's lean at the sun's azimuth %g deg (%s)", float(azimuth), path)
    return partial(lean.correct, sun_azimuth_deg=float(azimuth))


def detections_path(cfg: DictConfig, job: tuple) -> Path:
    """Where render_and_detect caches the detections of one job (truth_orbit arguments, poses, pointing errors)."""
    truth, _, phi = job
    return Path(cfg.paths.cache_dir) / "truths" / f"detections-{config_hash(_detections_key(cfg, truth, phi))}.parquet"


def for_many_frames(detector):
    """The detector set up for thousands of frames of one size: its network traced and frozen once
    (trn.detect.model.CraterDetector.inference_net), for a CNN detector or one wrapped in a pyramid."""
    for d in (detector, getattr(detector, "detector", None)):
        if d is not None and hasattr(d, "frozen_inference"):
            d.frozen_inference = True
    return detector


#: Frames to render and detect from which the work is shared among processes and the network traced.
MANY_FRAMES = 400
_RENDERER: tuple | None = None  # (world map, detector, normalize, camera) of a render + detect worker


def _init_renderer(map_cfg, detector_cfg: dict, normalize: dict, camera, many: bool, threads: int) -> None:
    """A render + detect worker's set-up (the configs resolved by the parent: a spawned worker has not
    registered trn's resolvers; in the parent's own process, `map_cfg` may be the map already built)."""
    global _RENDERER
    import torch

    torch.set_num_threads(threads)
    if threads == 1:  # a process per core: OpenCV's own pool (the extraction's Hough, contours) stays in it
        import cv2

        cv2.setNumThreads(1)
    detector = instantiate(detector_cfg)
    world_map = instantiate(map_cfg) if isinstance(map_cfg, dict) else map_cfg
    _RENDERER = (world_map, for_many_frames(detector) if many else detector, normalize, camera)


def _render_truth(poses: list, path: Path, chunk: int, progress=None) -> int:
    """Render one truth's frames in memory, detect them in batches, write the table whole (atomically)."""
    from trn.data.maps import normalize_percentile

    world_map, detector, normalize, camera = _RENDERER
    tables = []
    for lo in range(0, len(poses), chunk):
        images = [normalize_percentile(world_map.render(camera, p), **normalize) for p in poses[lo : lo + chunk]]
        for k, d in enumerate(detector.detect(images, None)):
            tables.append(d.assign(frame=lo + k))
        if progress is not None:
            progress(len(images))
    kept = [d for d in tables if len(d)] or tables[:1]  # empty frames add no rows (nor dtypes)
    with atomic_write(path) as tmp:  # a truth's detections exist only whole
        pd.concat(kept, ignore_index=True).to_parquet(tmp, index=False)
    return len(poses)


def render_and_detect(cfg: DictConfig, camera, jobs: list[tuple[dict, list, np.ndarray]], progress: bool = True,
                      chunk: int = 64, workers: int | None = None) -> list[list[dict[str, np.ndarray]]]:  # fmt: skip
    """The detector on every frame each truth sees: per job (truth_orbit arguments, render poses, pointing
    errors), the frames rendered in memory from `cfg.map` and detected in batches, the detections cached per
    truth (a content hash of everything that decides them). Returns per job the detections per frame, each a
    detection table as a dict of arrays (x, y, a, b, theta_deg, score).

    Truths are shared among `workers` processes (None: one per core), each rendering and detecting its truths
    with one torch thread: rendering and extraction are single-threaded, so a process per core keeps both
    cores busy where one process with two torch threads leaves one idle for a third of each frame."""
    folder = Path(cfg.paths.cache_dir) / "truths"
    folder.mkdir(parents=True, exist_ok=True)
    paths = [detections_path(cfg, job) for job in jobs]
    todo = [i for i, p in enumerate(paths) if not p.exists()]
    if todo:
        world_map = instantiate(cfg.map)
        if hasattr(world_map, "prefetch"):  # a world built on demand: its tiles for every truth, in one batch
            world_map.prefetch(camera, [p for i in todo for p in jobs[i][1]])
        total = sum(len(jobs[i][1]) for i in todo)
        n_workers = min(len(todo), max(1, int(workers or os.cpu_count() or 1)))
        many = total >= MANY_FRAMES  # a worker's start-up and the network's tracing cost ~10 s: worth it for many
        if not many:
            n_workers = 1
        resolved = (_pick(cfg.map), _pick(cfg.detector), _pick(cfg.data.normalize), camera, many)
        log.info("rendering and detecting %d frames of %d truths in %d process(es) (cached in %s)", total, len(todo),
                 n_workers, folder)  # fmt: skip
        start = time.perf_counter()
        bar = tqdm(total=total, desc="render + detect", unit="frame", disable=not progress, mininterval=2)
        try:
            if n_workers == 1:
                import torch

                _init_renderer(world_map, *resolved[1:], torch.get_num_threads())
                for i in todo:
                    _render_truth(jobs[i][1], paths[i], chunk, bar.update)
            else:
                from trn.sim.montecarlo import one_thread_per_worker, spawn_context

                with ProcessPoolExecutor(n_workers, mp_context=spawn_context(), initializer=_init_renderer,
                                         initargs=(*resolved, 1)) as pool:  # fmt: skip
                    with one_thread_per_worker():
                        futures = [pool.submit(_render_truth, jobs[i][1], paths[i], chunk) for i in todo]
                    try:
                        for fut in as_completed(futures):
                            bar.update(fut.result())
                    except BaseException:  # interrupted: the truths already written stay cached
                        pool.shutdown(wait=False, cancel_futures=True)
                        raise
        finally:
            bar.close()
        log.info("render + detect: %.1f frames/s", total / (time.perf_counter() - start))
    return [_per_frame(pd.read_parquet(path), len(poses)) for (_, poses, _), path in zip(jobs, paths, strict=True)]


def _per_frame(table: pd.DataFrame, n_frames: int) -> list[dict[str, np.ndarray]]:
    """A truth's detections table (a `frame` column) split into one dict of arrays per frame 0..n_frames-1:
    slices of each column's array at the frames' boundaries (25,000 small DataFrames, and a Series lookup per
    column of each, were half of mc_5km's set-up after render + detect)."""
    frame = table["frame"].to_numpy()
    order = np.argsort(frame, kind="stable")  # written in frame order already: the identity, kept for safety
    frame = frame[order]
    columns = {c: table[c].to_numpy()[order] for c in table.columns if c != "frame"}
    bounds = np.searchsorted(frame, np.arange(n_frames + 1))
    return [{c: v[lo:hi] for c, v in columns.items()} for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]


def setup_of(task: DictConfig) -> dict:
    """The set-up arguments of `build_monte_carlo` from a task's config (task=monte_carlo and those built on
    it: fault_matrix, the bench)."""
    return {k: _pick(task.get(k)) for k in SETUP_KEYS}


def trial_folder(cfg: DictConfig, setup: dict, name: str) -> Path:
    """The cache folder of a Monte Carlo's trials: keyed by everything that decides them (and the code)."""
    key = {k: _pick(cfg[k]) for k in ("camera", "catalog", "filter", "matcher", "measurement")}
    key["trajectory"] = _pick(cfg.data.datasets.trajectory)
    key["code"] = code_digest()
    key["task"] = {k: _pick(setup.get(k)) for k in SETUP_KEYS}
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
    realizations: int | None = None,
    dispersions: dict | None = None,
    attitude_error: dict | None = None,
    catalog_error: dict | None = None,
    intrinsics_error: dict | None = None,
    spread: dict | None = None,
    navigator_cls=None,
    error_correlation_time_s: float | None = None,
    progress: bool = True,
    bounds: bool = True,
    bound_folder: Path | None = None,
    workers: int | None = None,
) -> tuple[MonteCarlo, pd.DataFrame | None]:
    """Everything a Monte Carlo needs from the config groups and the task's set-up: `realizations` truths
    (each its own trajectory drawn from `dispersions`, its own attitude, catalog and intrinsics errors;
    trial i flies truth i mod K), each with its measurement source (rendered and detected, cached, if it
    needs images), the catalog near the tracks, the filter; trial i draws its initial error and noise from
    the generator seeded [seed, i]; only the first `frames` frames; the altimeter (None: none). Returns
    (monte_carlo, the Cramer-Rao bound curves per frame, pooled over the truths -- the root mean square over them
    of each truth's bound, as the trials' RMS error pools them; error_correlation_time_s adds the AR(1)-error
    bound; `bounds=False`: None, for callers that report none -- each truth's bound costs seconds: they are
    computed in `workers` processes (None: one per core) and kept per truth in `bound_folder` when given)."""
    camera = instantiate(cfg.camera)
    source = instantiate(cfg.measurement)
    model = TruthModel.from_config(dispersions, attitude_error, catalog_error, intrinsics_error, spread)
    K = max(1, int(realizations or 1))
    nominal = _pick(cfg.data.datasets.trajectory)
    if model.fixed and K > 1:
        log.warning("task.realizations=%d with no task.dispersions or task.spread: the truths share one trajectory", K)
    truths = [model.draw_truth(nominal, seed, j) for j in range(K)]
    trajectories = []
    for spec in truths:
        traj = instantiate(spec)
        trajectories.append(traj.iloc[: int(frames)].reset_index(drop=True) if frames else traj)
    dt = _time_step(trajectories[0])

    full = CraterIndex(instantiate(cfg.catalog))
    min_d = float(min(cfg.filter.min_diameter_px, source.min_diameter_px))
    index, near = restrict_catalog(full, camera, [truth_states(t)[0][:, 3:] for t in trajectories], min_d)
    log.info("catalog: %d craters, %d near the %d true trajectories", len(full), len(index), K)

    jobs, views = [], []
    for j, traj in enumerate(trajectories):
        x_true, t, _ = truth_states(traj)
        phi = (
            model.attitude.draw(len(traj), rng_for(seed, ATTITUDE_STREAM, j))
            if model.attitude
            else np.zeros((len(traj), 3))
        )
        poses, C_told = perturbed_attitudes(camera, x_true[:, 3:], phi)
        jobs.append((truths[j], poses, phi))
        views.append((x_true, t, C_told, poses))
    detections = render_and_detect(cfg, camera, jobs, progress) if source.needs_images else [None] * K
    lean = lean_correction(cfg) if source.needs_images else None
    if lean is not None:
        detections = [[lean(frame) for frame in dets] for dets in detections]

    sources = []
    for (x_true, _t, _C, poses), dets in zip(views, detections, strict=True):
        src = copy.copy(source)
        src.prepare(truth_in_view(index, camera, x_true[:, 3:], poses), dets)
        sources.append(src)

    matcher = instantiate(cfg.matcher)
    filt = instantiate(cfg.filter)  # a partial: the settings; the rest is known only here
    kw = {"landmark_sigma_m": model.catalog.position_sigma_m if model.catalog else 0.0, **filt.keywords}
    # The detector's error correlation along these truths' frames (cnn; white for simulated): for the filter
    # when it asks (auto), and for the correlated bound either way (the model the measurement supports).
    errors = (
        along_sources(
            sources,
            dt,
            min_diameter_px=source.min_diameter_px,
            fit_gate_px=source.fit_gate_px,
            matcher=matcher if source.fit_on == "fixes" else None,
        )
        if source.needs_images
        else None
    )  # (statistics, autocorrelation)
    tau, frames_tracked = _correlation_model(errors)
    if kw.get("error_correlation_time_s") == "auto":
        kw["error_correlation_time_s"], kw["error_track_frames"] = tau, frames_tracked
    kw.update(crater_state_model(errors, kw))
    error_correlation_time_s = error_correlation_time_s or tau
    if "auto" in (kw.get("acceleration_sigma"), kw.get("acceleration_time_s")):
        planned = [] if model.fixed else model.planning_arcs(nominal, seed, PLAN_ARCS)
        arcs = [instantiate(spec).iloc[: len(trajectories[0])] for spec in planned] or [trajectories[0]]
        kw.update(acceleration_model(cfg.data.datasets.trajectory, arcs, kw))
    if model.catalog:
        kw["landmark_track_frames"] = landmark_track_frames(sources)
    if kw.get("rotation_state"):  # the misalignment about the boresight, estimated
        kw["rotation_sigma_rad"] = rotation_sigma_rad(model)
    if kw.get("scale_state"):  # the camera's scale error, estimated
        kw["scale_sigma"] = scale_sigma(model)
    if kw.get("pointing_states"):  # estimated: not considered as well
        kw["pointing_sigma_px"] = pointing_sigma_px(model, views, camera)
    elif kw.get("consider_biases"):
        kw["consider_pointing_sigma_m"] = consider_sigma_m(model, views)
    nav = (navigator_cls or filt.func)(*filt.args, **kw, camera=camera, index=index, matcher=matcher, dt=dt,
                                       altimeter_sigma_m=altimeter_sigma_m)  # fmt: skip
    realized = []
    for j, ((x_true, t, C_told, _poses), src) in enumerate(zip(views, sources, strict=True)):
        # Truth j's catalog errors are drawn over the craters near its own trajectory alone, so they are the same
        # whatever other truths share the catalog (runs with different task.realizations stay paired).
        idx = (CraterIndex(model.catalog.perturb(index.catalog, rng_for(seed, CATALOG_STREAM, j), index.radius,
                                                 rows=near[j]),
                           index.radius) if model.catalog else index)  # fmt: skip
        cam = model.intrinsics.perturb(camera, rng_for(seed, INTRINSICS_STREAM, j)) if model.intrinsics else camera
        realized.append(Truth(x_true=x_true, t=t, C=C_told, source=src, navigator=nav.with_view(idx, cam)))
    init = InitialError(**_pick(initial_error))
    first = realized[0]
    mc = MonteCarlo(first.navigator, first.source, first.x_true, first.t, first.C, init, altimeter_sigma_m, int(seed),
                    truths=realized, truth_model=model, detector_errors=errors)  # fmt: skip

    if not bounds:
        return mc, None
    # The bounds of the simulated system (truth dynamics, no process noise, each truth's own craters in view):
    # per truth, pooled over the truths (what the trials' RMS over those truths is set against).
    fit = _fitted(errors)
    common_sigma_px = pointing_sigma_px(model, views, camera)
    args = (_pick(cfg.data.datasets.trajectory), dt, float(source.sigma_px), error_correlation_time_s, tau,
            frames_tracked, fit, model.catalog.position_sigma_m if model.catalog else 0.0, common_sigma_px,
            rotation_sigma_rad(model), scale_sigma(model))  # fmt: skip
    curves = truth_bounds(mc, args, bound_folder, workers, progress)
    return mc, summary.pooled_bound_curves(curves)


#: Fewer truths' bounds than this are computed in the calling process (a worker's start costs seconds).
PARALLEL_BOUNDS = 8


def truth_bounds(mc: MonteCarlo, args: tuple, folder: Path | None = None, workers: int | None = None,
                 progress: bool = True) -> list[pd.DataFrame]:  # fmt: skip
    """Each truth's bound curves (`_truth_bound(mc.on_truth(j), *args)`), in `workers` processes (None: one per
    core) and kept in `folder` (`bound_00007.parquet`; None: not kept), so a run interrupted after its bounds, or
    rerun on the same set-up, reads them: 500 truths cost ~15 min on one core."""
    K = mc.realizations
    paths = [folder / f"bound_{j:05d}.parquet" if folder else None for j in range(K)]
    todo = [j for j, p in enumerate(paths) if p is None or not p.exists()]
    if folder and todo:
        folder.mkdir(parents=True, exist_ok=True)
    curves: dict[int, pd.DataFrame] = {}
    bar = tqdm(total=K, initial=K - len(todo), desc="bounds", unit="truth", disable=not progress or K == 1)

    def keep(j: int, curve: pd.DataFrame) -> None:
        if paths[j] is not None:
            with atomic_write(paths[j]) as tmp:
                curve.to_parquet(tmp)
        curves[j] = curve
        bar.update()

    n = max(1, int(workers or os.cpu_count() or 1)) if len(todo) >= PARALLEL_BOUNDS else 1
    try:
        pool_map(_bound_of_truth, (mc, args), todo, n, keep)
    finally:
        bar.close()
    return [curves[j] if j in curves else pd.read_parquet(paths[j]) for j in range(K)]


def _bound_of_truth(state: tuple[MonteCarlo, tuple], j: int) -> pd.DataFrame:
    mc, args = state
    return _truth_bound(mc.on_truth(j), *args)


def _truth_bound(mc: MonteCarlo, truth_cfg, dt: float, sigma_true: float, error_correlation_time_s: float | None,
                 tau: float | None, frames_tracked: float | None, fit: dict, landmark_sigma_m: float,
                 common_sigma_px: float, turn_sigma_rad: float = 0.0,
                 scale_sigma_rel: float = 0.0) -> pd.DataFrame:  # fmt: skip
    """The bound curves along one truth (`mc` on it): white errors of the source's sigma; with a correlation time,
    the AR(1) version; and the error model the simulated system has (the detector's measured bias, drift and
    white rest, its catalog, pointing and camera-scale errors), whatever model the filter was told."""
    omega = OMEGA_MOON if truth_cfg.get("moon_rotation", True) else 0.0
    mu = float(truth_cfg.get("mu", GM_MOON))
    Phi = dynamics.truth_transition(mc.x_true, dt, mu, omega, gravity_degree=truth_cfg.get("gravity_degree"),
                                    gravity_file=truth_cfg.get("gravity_file"))  # fmt: skip
    bound = summary.bound_curves(simulated_system_bound(mc, sigma_true, omega, mu=mu, transitions=Phi), mc.x_true)
    if error_correlation_time_s:  # the correlated-error version: AR(1) pixel errors of this correlation time
        rho = float(np.exp(-dt / float(error_correlation_time_s)))
        tracked = frames_tracked if error_correlation_time_s == tau else None
        B = simulated_system_bound(mc, sigma_true, omega, rho=rho, mu=mu, transitions=Phi, track_frames=tracked)
        bound = pd.concat([bound, summary.bound_curves(B, mc.x_true, prefix="pcrb_ar1")], axis=1)
    nav = mc.navigator
    if nav.acceleration_sigma is not None:  # the field beyond the filter's as its prior has it: unknown, per truth
        B = simulated_system_bound(mc, sigma_true, omega, mu=mu, transitions=Phi,
                                   acceleration_sigma=nav.acceleration_sigma,
                                   acceleration_time_s=float(nav.acceleration_time_s),
                                   acceleration_axes=nav.acceleration_axes)  # fmt: skip
        bound = pd.concat([bound, summary.bound_curves(B, mc.x_true, prefix="pcrb_field")], axis=1)
    if fit or landmark_sigma_m or common_sigma_px or turn_sigma_rad or scale_sigma_rel:
        # the offsets common to a frame's craters per image axis (as the filter's auto model has them)
        offset, shading, tau_g = (np.asarray(_fitted_value(fit, k, 0.0), float)
                                  for k in ("common_offset_px", "common_sigma_px", "common_time_s"))  # fmt: skip
        constant = np.hypot(common_sigma_px, offset)  # pointing + detector offset
        B = crater_state_bound(mc, fit.get("drift_white_sigma_px", sigma_true), fit.get("drift_bias_sigma_px", 0.0),
                               fit.get("drift_sigma_pxps", 0.0), landmark_sigma_m, constant,
                               shading, np.where(np.isfinite(tau_g), tau_g, 0.0),
                               transitions=Phi,
                               common_drift_sigma_pxps=fit.get("drift_common_sigma_pxps", 0.0),
                               rotation_sigma_rad=turn_sigma_rad, scale_sigma=scale_sigma_rel)  # fmt: skip
        bound = pd.concat([bound, summary.bound_curves(B, mc.x_true, prefix="pcrb_corr")], axis=1)
    return bound


def _correlation_model(errors: tuple[dict, pd.DataFrame] | None) -> tuple[float | None, float | None]:
    """(AR(1) correlation time (s), median frames a crater is tracked) of the detector's errors measured along
    the truths' frames (`along_sources`); (None, None) when there are none or they look white."""
    if errors is None:
        return None, None
    stats = errors[0]
    tau, n = stats["error_correlation_time_s"], stats["error_track_frames_median"]
    log.info("detector error correlation time %.1f s measured along the truths' frames (lag-1 rho %.3f), "
             "craters tracked %.0f frames (median)", tau, stats["error_lag1_correlation"], n)  # fmt: skip
    return (tau, n) if np.isfinite(tau) and tau > 0 else (None, None)


def _fitted(errors: tuple[dict, pd.DataFrame] | None) -> dict:
    """The detector's error statistics when the bias + drift fit found tracks to fit ({} otherwise)."""
    return errors[0] if errors is not None and errors[0].get("drift_tracks") else {}


def crater_state_model(errors: tuple[dict, pd.DataFrame] | None, kw: dict) -> dict:
    """`filter.crater_bias_sigma_px` / `crater_drift_sigma_pxps` / `crater_white_sigma_px` = auto: the bias +
    drift + white fit of the detector's errors along the truths' frames (`trn.eval.correlation.drift_fit`).
    `common_offset_sigma_px` / `common_bias_sigma_px` / `common_bias_time_s` = auto: the offset common to a
    frame's craters (`common_mode_fit`). A simulated source's errors are white: no detector bias, drift or
    common offset, white the filter's sigma (its crater states then carry the catalog error alone; with no
    catalog error either, there are none)."""
    keys = {"crater_bias_sigma_px": "drift_bias_sigma_px", "crater_drift_sigma_pxps": "drift_sigma_pxps",
            "crater_white_sigma_px": "drift_white_sigma_px", "common_offset_sigma_px": "common_offset_px",
            "common_bias_sigma_px": "common_sigma_px", "common_bias_time_s": "common_time_s",
            "common_drift_sigma_pxps": "drift_common_sigma_pxps"}  # fmt: skip
    if "auto" not in (kw.get(k) for k in keys):
        return {}
    white = {"crater_bias_sigma_px": 0.0, "crater_drift_sigma_pxps": 0.0, "crater_white_sigma_px": None,
             "common_offset_sigma_px": 0.0, "common_bias_sigma_px": 0.0, "common_bias_time_s": None,
             "common_drift_sigma_pxps": 0.0}  # fmt: skip
    stats = _fitted(errors) or None
    out = {k: (_fitted_value(stats, v, white[k]) if stats else white[k]) if kw.get(k) == "auto" else kw.get(k)
           for k, v in keys.items()}  # fmt: skip
    tau = out["common_bias_time_s"]
    if isinstance(tau, list):  # per image axis: a time not measured is a constant offset there
        out["common_bias_time_s"] = [t if np.isfinite(t) else 0.0 for t in tau]
    elif tau is not None and not np.isfinite(tau):
        out["common_bias_time_s"] = None  # constant over the lags measured
    if not out["crater_bias_sigma_px"] and not out["crater_drift_sigma_pxps"] and not kw.get("landmark_sigma_m"):
        out["crater_bias_sigma_px"] = None  # nothing persistent per crater: no crater states
    if kw.get("crater_bias_sigma_px") is None:  # no crater states asked for: their other keys mean nothing
        for k in ("crater_bias_sigma_px", "crater_drift_sigma_pxps", "crater_white_sigma_px",
                  "common_drift_sigma_pxps"):  # fmt: skip
            out[k] = None
    log.info("filter: crater states, bias %s px, drift %s px/s, white %s px; common offset %s px constant, %s px "
             "Gauss-Markov of %s s, common drift %s px/s (%s)",
             *(out[k] for k in keys), "fitted along the truths' frames" if stats else "white errors")  # fmt: skip
    return out


def _fitted_value(stats: dict, key: str, default):
    """A fitted statistic; for the offsets common to a frame's craters, per image axis ([u, v]) where the fit
    has them (`common_mode_fit`: common_offset_x_px, ...)."""
    if key.startswith("common_"):
        stem, unit = key.rsplit("_", 1)  # common_offset_px -> common_offset_x_px, common_offset_y_px
        x, y = (f"{stem}_{a}_{unit}" for a in "xy")
        if x in stats and y in stats:
            return [float(stats[x]), float(stats[y])]
    return stats.get(key, default)


def acceleration_model(trajectory_cfg, arcs: list[pd.DataFrame] | None, kw: dict) -> dict:
    """`filter.acceleration_sigma` / `acceleration_time_s` = auto: the Gauss-Markov fit of what the filter's
    point mass leaves out of the truth's field along the *planned* arcs (`arcs`: the nominal trajectory and,
    with a `task.spread`, arcs drawn from the truths' distribution on their own stream -- the mission as
    planned, known before flight; the trials' truths are not looked at; None: the nominal alone) -- sigma
    the rms per axis, tau the 1/e time of its autocorrelation (`trn.nav.gravity.gauss_markov_fit`). No field
    in the truth: no states."""
    from trn.nav import gravity as sh

    degree = sh.truth_gravity_degree(trajectory_cfg)
    if degree < 2:
        log.info("filter.acceleration_sigma=auto: the truth is the point mass, no Gauss-Markov acceleration states")
        return {"acceleration_sigma": None, "acceleration_time_s": 1.0}
    arcs = arcs or [instantiate(trajectory_cfg)]
    field = sh.truth_gravity(degree, trajectory_cfg.get("gravity_file"))
    mu = float(trajectory_cfg.get("mu", GM_MOON))
    filter_degree = int(kw.get("gravity_degree") or 0)
    own = sh.truth_gravity(filter_degree, kw.get("gravity_file")) if filter_degree >= 2 else None
    # the filter's own field, when it has one: the states carry what the truth has beyond it
    series = [sh.left_out_along_local_axes(frames, field, mu, own) for frames in arcs]  # up, along, cross track
    fit = sh.gauss_markov_fit(series, _time_step(arcs[0]))
    out = {"acceleration_sigma": kw["acceleration_sigma"], "acceleration_time_s": kw["acceleration_time_s"]}
    if out["acceleration_sigma"] == "auto":  # per local axis: mostly radial at orbit height
        out["acceleration_sigma"] = fit["sigma_components_mps2"]
    if out["acceleration_time_s"] == "auto":
        out["acceleration_time_s"] = fit["tau_s"]
    sigma = out["acceleration_sigma"]
    if sigma is None:
        return out  # no states asked for (filter.acceleration_sigma=null): the fitted tau means nothing
    log.info("filter: Gauss-Markov acceleration states, sigma %s m/s^2, tau %.0f s (the degree-%d field minus the "
             "filter's %s along %s)",
             ", ".join(f"{float(v):.2e}" for v in sigma) + " (up, along, cross track)" if np.ndim(sigma)
             else f"{float(sigma):.2e} per axis", out["acceleration_time_s"], degree,
             f"degree-{filter_degree} field" if filter_degree >= 2 else "point mass",
             "the nominal trajectory" if len(arcs) == 1 else f"{len(arcs)} planned arcs")  # fmt: skip
    return out


def consider_sigma_m(model: TruthModel, views: list) -> float:
    """Per-axis horizontal sigma (m) of the offset no crater fix separates from the position: a fixed camera
    misalignment seen from the median altitude (h e). (The catalog's errors differ crater by crater: they are
    in R, `landmark_track_frames`.)"""
    if not (model.attitude and model.attitude.misalignment_arcsec):
        return 0.0
    h = float(np.median([np.median(np.linalg.norm(v[0][:, 3:], axis=1)) for v in views])) - R_MOON
    return float(h * model.attitude.misalignment_arcsec * ARCSEC)


def scale_sigma(model: TruthModel) -> float:
    """The camera model's relative scale error, 1 sigma (the filter's scale state, the correlated bound's)."""
    return float(model.intrinsics.scale_sigma) if model.intrinsics else 0.0


def rotation_sigma_rad(model: TruthModel) -> float:
    """The misalignment's 1 sigma about the boresight (rad): the image's turn (the filter's rotation state, the
    correlated bound's)."""
    return float(model.attitude.misalignment_arcsec * ARCSEC) if model.attitude else 0.0


def pointing_sigma_px(model: TruthModel, views: list, camera) -> float:
    """The misalignment's offset in the image (px, per axis): its ground offset (`consider_sigma_m`) at the
    image scale of the nadir point from the median altitude (orthographic: 1 / gsd; pinhole: f / h, so
    f e -- the same at every altitude)."""
    sigma_m = consider_sigma_m(model, views)
    if not sigma_m:
        return 0.0
    up = views[0][0][0, 3:] / np.linalg.norm(views[0][0][0, 3:])
    radius = float(np.median([np.median(np.linalg.norm(v[0][:, 3:], axis=1)) for v in views]))
    return sigma_m * float(camera.pixels_per_metre(nadir_pose(up * radius), (up * R_MOON)[None])[0])


def landmark_track_frames(sources: list) -> float:
    """Median number of frames a catalog crater stays in view (frames in which the source reports it at the
    truth), over the truths: how long its catalog error stays the same in the filter's measurements."""
    lengths = []
    for src in sources:
        rows = np.concatenate([np.asarray(src.true_detections(k)["catalog_row"]) for k in range(len(src.truth))])
        if len(rows):
            lengths.append(np.unique(rows, return_counts=True)[1])
    return float(np.median(np.concatenate(lengths))) if lengths else 1.0


def _time_step(traj: pd.DataFrame) -> float:
    dts = np.diff(traj["t"].to_numpy(float))
    if len(dts) and not np.allclose(dts, dts[0]):
        raise ValueError("data.datasets.trajectory: the filter expects a constant time step")
    return float(dts[0]) if len(dts) else 1.0

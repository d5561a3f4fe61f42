"""Monte Carlo of the navigation filter: N trials, each flying one of K truths (trial i: truth i mod K, with
its own trajectory, detections, attitude, catalog and camera errors) from its own initial error and noise.

Each trial has its own seed (`[seed, trial]`), so any trial can be re-run alone and gives the same result
in any process. Trials run in parallel on local cores (spawned processes), and each finished trial is
written to the run's trial folder at once: a run that is interrupted and started again computes only the
missing trials and gives the same statistics as an uninterrupted run.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor, as_completed
from contextlib import contextmanager
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from trn.atomic import atomic_write
from trn.geo.frames import local_axes
from trn.nav.ekf import nees
from trn.nav.navigator import CraterNavigator
from trn.sim.sources import frame_at

log = logging.getLogger(__name__)

#: The errors along the truth's local axes -- up (radial), along track (the horizontal velocity's direction),
#: cross track -- signed, and each axis's NEES (1 dof): which direction the filter is overconfident in, and
#: whether an error is a bias every trial shares (a mean far from zero) or spread.
LOCAL_AXES = ("up", "along", "cross")
LOCAL_COLUMNS = [f"{q}_{part}_{a}" for part in ("pos", "vel") for q in ("err", "nees") for a in LOCAL_AXES]

COLUMNS = ["trial", "frame", "t", "err_pos_prior", "err_pos", "err_horiz", "err_alt", "err_vel", "sig3_pos",
           "sig3_horiz", "sig3_alt", "sig3_vel", "nees", "matched", "used", "correct", "nis", "r_scale",
           "healthy", "regated", "nees_pos", "nees_vel", "nees_alt", *LOCAL_COLUMNS]  # fmt: skip


@dataclass
class InitialError:
    """The paper's two set-ups: a fixed 5 km error in a random direction (`fixed`), or 1 km sigma per axis
    (`gaussian`); velocity N(0, velocity_sigma_mps) per axis. P0 states the same uncertainty."""

    mode: str = "fixed"
    position_km: float = 5.0
    velocity_sigma_mps: float = 10.0

    def __post_init__(self):
        if self.mode not in ("fixed", "gaussian"):
            raise ValueError(f"task.initial_error.mode={self.mode!r}: expected 'fixed' or 'gaussian'")

    @property
    def position_sigma_m(self) -> float:
        """Per-axis sigma: a fixed magnitude m in a uniform direction has E[e_i^2] = m^2 / 3."""
        s = self.position_km * 1e3
        return s / np.sqrt(3.0) if self.mode == "fixed" else s

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        dv = rng.normal(0.0, self.velocity_sigma_mps, 3)
        if self.mode == "fixed":
            u = rng.normal(size=3)
            dr = self.position_km * 1e3 * u / np.linalg.norm(u)
        else:
            dr = rng.normal(0.0, self.position_km * 1e3, 3)
        return np.concatenate([dv, dr])

    def P0(self) -> np.ndarray:
        return np.diag([self.velocity_sigma_mps**2] * 3 + [self.position_sigma_m**2] * 3)


@dataclass
class Truth:
    """One realization of the truth: its states, times, the attitudes the filter is told, its prepared
    measurement source, and the filter as it sees this realization (its catalog and camera model)."""

    x_true: np.ndarray
    t: np.ndarray
    C: np.ndarray
    source: object
    navigator: CraterNavigator


@dataclass
class MonteCarlo:
    navigator: CraterNavigator
    source: object  # SimulatedSource | CnnSource, prepared
    x_true: np.ndarray  # (N, 6) [v, r] per frame
    t: np.ndarray  # (N,)
    C: np.ndarray  # (N, 3, 3) true attitudes
    initial: InitialError
    altimeter_sigma_m: float | None = None
    seed: int = 0
    diverged_m: float = 200e3  # a trial whose error passes this has diverged: stop it, keep its record
    truths: list[Truth] | None = None  # the K realizations (None: the one above); trial i flies i mod K
    truth_model: object = None  # trn.sim.truths.TruthModel: what the realizations drew (for the summary)
    detector_errors: tuple | None = None  # (statistics, autocorrelation) along the truths' frames (cnn mode)

    @property
    def realizations(self) -> int:
        return len(self.truths) if self.truths else 1

    def on_truth(self, j: int) -> MonteCarlo:
        """This Monte Carlo on its truth j alone."""
        t = self.truths[j]
        return replace(self, navigator=t.navigator, source=t.source, x_true=t.x_true, t=t.t, C=t.C, truths=None)

    def run_trial(self, trial: int) -> pd.DataFrame:
        j = int(trial) % self.realizations
        df = (self.on_truth(j) if self.truths else self)._run(trial)
        df["realization"] = j
        return df

    def _run(self, trial: int) -> pd.DataFrame:
        rng = np.random.default_rng([int(self.seed), int(trial)])
        nav, N = self.navigator, len(self.x_true)
        x = nav.initial_state(self.x_true[0] + self.initial.sample(rng))
        P = nav.initial_covariance(self.initial.P0(), x)
        radius = nav.radius
        out = np.full((N, len(COLUMNS)), np.nan)
        for k in range(N):
            xt = self.x_true[k]
            alt = float(np.linalg.norm(xt[3:]) - radius)
            frame = frame_at(self.source, k, rng, self.C[k], alt, self.altimeter_sigma_m)
            prior = float(np.linalg.norm(x[3:6] - xt[3:]))
            x, P, info = nav.update(x, P, frame, k)
            P_rep = nav.reported_covariance(x, P)  # what the filter states, consider terms included
            e = x[3:6] - xt[3:]
            up = xt[3:] / np.linalg.norm(xt[3:])
            e_up = float(e @ up)
            Prr = P_rep[3:6, 3:6]
            var_up = float(up @ Prr @ up)
            out[k] = [trial, k, self.t[k], prior, np.linalg.norm(e), np.linalg.norm(e - e_up * up), e_up,
                      np.linalg.norm(x[:3] - xt[:3]), 3 * np.sqrt(np.trace(Prr)),
                      3 * np.sqrt(max(np.trace(Prr) - var_up, 0.0)), 3 * np.sqrt(var_up),
                      3 * np.sqrt(np.trace(P[:3, :3])), nees(x[:6], P_rep[:6, :6], xt) if info.healthy else np.nan,
                      info.matched, info.used, info.correct, info.nis, info.r_scale, info.healthy,
                      info.regated, *_nees_parts(x, P_rep, xt, up, info.healthy),
                      *_local_parts(x, P_rep, xt, info.healthy)]  # fmt: skip
            if not info.healthy or out[k, 4] > self.diverged_m:
                break
            if k + 1 < N:
                x, P = nav.predict(x, P)
        df = pd.DataFrame(out, columns=COLUMNS)
        df["trial"], df["frame"] = trial, np.arange(N)
        return df


def _nees_parts(x: np.ndarray, P: np.ndarray, xt: np.ndarray, up: np.ndarray, healthy: bool) -> list[float]:
    """NEES of the position (3 dof), the velocity (3) and the radial position (1) on their own: which part of
    the state the filter is overconfident about, where the 6-state NEES says only that it is."""
    if not healthy:
        return [np.nan] * 3
    e_r = x[3:6] - xt[3:]
    return [nees(x[3:6], P[3:6, 3:6], xt[3:]), nees(x[:3], P[:3, :3], xt[:3]),
            float((e_r @ up) ** 2 / (up @ P[3:6, 3:6] @ up))]  # fmt: skip


def _local_parts(x: np.ndarray, P: np.ndarray, xt: np.ndarray, healthy: bool) -> list[float]:
    """LOCAL_COLUMNS: per part (position, velocity) the signed errors along the truth's local axes
    (`trn.geo.frames.local_axes`), then their NEES."""
    if not healthy:
        return [np.nan] * len(LOCAL_COLUMNS)
    T = local_axes(xt[:3], xt[3:6])
    out = []
    for s in (slice(3, 6), slice(0, 3)):
        e = T @ (x[s] - xt[s])
        var = np.einsum("ij,jk,ik->i", T, P[s, s], T)
        out += [*e, *(e * e / var)]
    return out


# -- running many trials ------------------------------------------------------------------------------
_STATE: object = None  # in a pool's worker: what every item's work reads (the Monte Carlo), sent once


def _init_worker(state: object) -> None:
    global _STATE
    _STATE = state


#: The thread pools of the numerical libraries, read once when each is imported.
THREAD_ENV = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


@contextmanager
def one_thread_per_worker():
    """Spawned workers started inside this block run their BLAS (and OpenMP) on one thread: there is a process
    per core already, and two processes each spinning a BLAS pool over the same two cores on the filter's small
    matrices ran the Monte Carlo's trials 3.1x slower (16 trials of mc_5km: 61.5 s, 19.9 s on one thread).
    The variables must be set when a child imports numpy, so they stay set while the pool starts its
    workers; the parent's own pools (already loaded) are untouched. A value the user set is kept."""
    saved = {k: os.environ.get(k) for k in THREAD_ENV}
    for k in THREAD_ENV:
        os.environ.setdefault(k, "1")
    try:
        yield
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _apply(work: Callable, item):
    return work(_STATE, item)


def pool_map(work: Callable, state: object, items: list, workers: int, keep: Callable) -> None:
    """`keep(item, work(state, item))` for every item, as each finishes: in `workers` spawned processes (each
    sent `state` once, its BLAS on one thread), or here for one. `work` is a module-level function (it is
    pickled by name). Interrupted: what `keep` already kept stays, the queued items are dropped."""
    items = list(items)
    workers = min(max(1, int(workers)), len(items)) if items else 1
    if workers == 1:
        for item in items:
            keep(item, work(state, item))
        return
    with one_thread_per_worker():
        pool = ProcessPoolExecutor(workers, mp_context=spawn_context(), initializer=_init_worker, initargs=(state,))
        futures = {pool.submit(_apply, work, item): item for item in items}
    try:
        for fut in as_completed(futures):
            keep(futures[fut], fut.result())
    except BaseException:  # interrupted: do not wait for the queued items
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown()


def _trial(mc: MonteCarlo, trial: int) -> pd.DataFrame:
    return mc.run_trial(trial)


def spawn_context():
    """The `spawn` context, usable in any launcher's worker. A spawned child re-applies its parent's global
    start method before anything else; inside a joblib (loky) worker that method is `loky`, which a plain
    child cannot find (`ValueError: cannot find context for 'loky'`), so the pool's workers died and the
    job waited on them. The worker's global method is set back to the standard library's `spawn` first."""
    if multiprocessing.get_start_method(allow_none=True) not in (None, "fork", "spawn", "forkserver"):
        multiprocessing.set_start_method("spawn", force=True)
    return multiprocessing.get_context("spawn")


def trial_path(folder: Path, trial: int) -> Path:
    return folder / f"trial_{trial:05d}.parquet"


def _save(folder: Path, df: pd.DataFrame) -> None:
    path = trial_path(folder, int(df["trial"].iloc[0]))
    with atomic_write(path) as tmp:  # a trial file exists only whole
        df.to_parquet(tmp, index=False)


def run_trials(
    mc: MonteCarlo, n_trials: int, folder: Path, n_jobs: int = -1, progress: bool = True
) -> tuple[pd.DataFrame, int]:
    """All trials 0..n_trials-1, reusing those already in `folder`. Returns (per-frame table, newly run)."""
    folder.mkdir(parents=True, exist_ok=True)
    todo = [i for i in range(n_trials) if not trial_path(folder, i).exists()]
    if len(todo) < n_trials:
        log.info("Monte Carlo: %d of %d trials already done in %s", n_trials - len(todo), n_trials, folder)
    workers = (os.cpu_count() or 1) if n_jobs in (None, -1) else max(1, int(n_jobs))
    bar = tqdm(total=n_trials, initial=n_trials - len(todo), desc="trials", unit="trial", disable=not progress,
               mininterval=1)  # fmt: skip

    def keep(_trial: int, df: pd.DataFrame) -> None:  # saved as it comes: an interrupted run keeps it
        _save(folder, df)
        bar.update()

    try:
        pool_map(_trial, mc, todo, workers, keep)
    finally:
        bar.close()
    table = pd.concat([pd.read_parquet(trial_path(folder, i)) for i in range(n_trials)], ignore_index=True)
    return table, len(todo)

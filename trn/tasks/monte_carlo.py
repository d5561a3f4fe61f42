"""``+experiment=mc_5km`` / ``mc_1km_500`` / ...: the navigation Monte Carlo of the paper's Section IV.

K truths (`data.datasets.trajectory` with `task.dispersions`, attitude, catalog and intrinsics errors) ->
a measurement source per truth (`measurement=cnn`: its frames rendered and detected, cached per truth;
`measurement=simulated`: truth + noise) -> N filter trials, trial i on truth i mod K (`filter`, `matcher`)
-> per-frame statistics, the Cramer-Rao bound, figures, and a summary beside the paper's claims.
The set-up is built by ``trn.sim.setup``.
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd
from omegaconf import DictConfig

from trn.nav.gravity import truth_gravity_degree
from trn.sim import summary
from trn.sim.montecarlo import run_trials
from trn.sim.setup import build_monte_carlo, trial_folder
from trn.tracking.base import metrics_json
from trn.workflow import publish as publishing

log = logging.getLogger(__name__)


def _print_table(metrics: dict, paper: dict) -> pd.DataFrame:
    rows = [
        ("initial 3D position error (m, mean)", "initial_pos_mean_m"),
        ("final 3D position error (m, mean)", "final_pos_mean_m"),
        ("final 3D position error (m, RMS)", "final_pos_rms_m"),
        ("final 3D position error of the converged runs (m, mean)", "final_pos_mean_converged_m"),
        ("final 3D position error of the converged runs (m, RMS)", "final_pos_rms_converged_m"),
        ("steady-state 3D position error (m, mean)", "steady_pos_mean_m"),
        ("final horizontal error (m, mean)", "final_horiz_mean_m"),
        ("final altitude error (m, mean |.|)", "final_alt_mean_m"),
        ("final velocity error (m/s, mean)", "final_vel_mean_mps"),
        ("final velocity error of the converged runs (m/s, mean)", "final_vel_mean_converged_mps"),
        ("steady-state velocity error (m/s, mean)", "steady_vel_mean_mps"),
        ("PCRB steady-state 3D position (m), white errors", "pcrb_steady_pos_m"),
        ("PCRB steady-state 3D position (m), AR(1) errors", "pcrb_ar1_steady_pos_m"),
        ("PCRB steady-state 3D position (m), the measured error model", "pcrb_correlated_steady_pos_m"),
        (
            "PCRB steady-state 3D position (m), white errors, the field beyond the filter's unknown",
            "pcrb_field_steady_pos_m",
        ),
        ("converged runs (fraction)", "converged_fraction"),
        ("lock lost: stopped or final error above the limit (fraction)", "lock_loss_fraction"),
        ("trials alive at the last frame", "final_trials_alive"),
        ("truth realizations", "realizations"),
        ("std between realizations of the steady-state 3D error (m)", "between_realization_std_m"),
        ("NEES inside 95% band (fraction of frames)", "nees_in_band_fraction"),
        ("NEES inside 95% band over the steady state alone (fraction of its frames)", "steady_nees_in_band_fraction"),
        ("3D error inside the filter's 3 sigma (fraction of trial-frames)", "inside_3sigma_fraction"),
        ("matches used per frame", "matches_per_frame"),
        ("correct matches (fraction)", "correct_match_fraction"),
        ("gate bypassed, regated (fraction of trial-frames)", "regated_fraction"),
    ]
    table = pd.DataFrame(
        [(label, metrics[key], str(paper.get(key, ""))) for label, key in rows if key in metrics],
        columns=["quantity", "trn", "paper"],
    )
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}" if abs(v) < 10 else f"{v:.1f}"))
    return table


def run(cfg: DictConfig, tracker, n_trials: int, n_jobs: int, seed: int, frames: int | None, initial_error: dict,
        altimeter_sigma_m: float | None, steady_fraction: float, converged_m: float, publish_dir: str | None,
        paper: dict | None, progress: bool, error_correlation_time_s: float | None = None,
        realizations: int | None = None, dispersions: dict | None = None, attitude_error: dict | None = None,
        catalog_error: dict | None = None, intrinsics_error: dict | None = None, spread: dict | None = None,
        publish: bool | None = None) -> dict[str, float]:  # fmt: skip
    # The settings and their defaults: conf/task/monte_carlo.yaml.
    name = str(cfg.get("name", "monte_carlo"))
    setup = {"seed": seed, "frames": frames, "initial_error": initial_error, "altimeter_sigma_m": altimeter_sigma_m,
             "realizations": int(realizations or n_trials), "dispersions": dispersions,
             "attitude_error": attitude_error, "catalog_error": catalog_error,
             "intrinsics_error": intrinsics_error, "spread": spread}  # fmt: skip
    folder_trials = trial_folder(cfg, setup, name)
    # the bounds are kept beside the trials they are set against (the same key), per AR(1) time asked for
    bounds_at = folder_trials / (f"bounds-ar1-{error_correlation_time_s:g}s" if error_correlation_time_s else "bounds")
    workers = None if n_jobs in (None, -1) else int(n_jobs)
    mc, bound = build_monte_carlo(cfg, **setup, error_correlation_time_s=error_correlation_time_s, progress=progress,
                                  bound_folder=bounds_at, workers=workers)  # fmt: skip
    source, matcher, traj_frames = mc.source, mc.navigator.matcher, len(mc.x_true)
    start = time.perf_counter()
    table, ran = run_trials(mc, int(n_trials), folder_trials, n_jobs, progress)
    seconds = time.perf_counter() - start
    stats = pd.concat([summary.per_frame(table), bound], axis=1)
    metrics = summary.summarize(table, stats, steady_fraction, converged_m)
    metrics.update(mc.truth_model.summary())
    metrics["trials_run"] = float(ran)
    metrics["mc_seconds"] = seconds
    metrics["truth_gravity_degree"] = float(truth_gravity_degree(cfg.data.datasets.trajectory))  # 0: point mass
    nav = mc.navigator  # the filter's model of what its point mass leaves out (0: white Q alone)
    metrics["filter_gravity_degree"] = float(nav.gravity_degree or 0)
    sigma_a = np.zeros(3) if nav.acceleration_sigma is None else nav.acceleration_sigma
    metrics["filter_acceleration_sigma_mps2"] = float(np.sqrt(np.mean(sigma_a**2)))  # rms over the three axes
    for axis, value in zip(("up", "along", "cross"), sigma_a, strict=True):  # local axes; equal if isotropic
        metrics[f"filter_acceleration_sigma_{axis}_mps2"] = float(value)
    states = nav.acceleration_sigma is not None
    metrics["filter_acceleration_time_s"] = float(nav.acceleration_time_s) if states else 0.0
    if ran:
        metrics["trials_per_s"] = ran / seconds
    print(f"\n{name}: {int(n_trials)} trials on {mc.realizations} truths x {traj_frames} frames, "
          f"measurement={source.kind}, "
          f"matcher={type(matcher).__name__}, altimeter={'off' if not altimeter_sigma_m else f'{altimeter_sigma_m} m'}"
          f"  ({ran} run now in {seconds:.1f} s, {int(n_trials) - ran} reused from {folder_trials})")  # fmt: skip
    extra = {}
    if mc.detector_errors is not None:  # what R should know about the detector: measured along these very frames
        errors, acf = mc.detector_errors
        metrics.update(errors)
        print(
            f"detector errors along the tracks ("
            f"{'the fixes the matcher takes at the truth' if errors.get('error_fixes_only') else 'every detection'}"
            f", {int(errors['error_matches'])} matches): robust sigma {errors['error_sigma_robust_px']:.3f} px, "
            f"beyond 2 px {errors['error_beyond_2px_fraction']:.3f}, lag-1 correlation "
            f"{errors['error_lag1_correlation']:.3f}, AR(1) correlation time {errors['error_correlation_time_s']:.1f} s"
        )
        extra = {
            "error_autocorrelation.csv": acf,
            "error_autocorrelation.png": summary.autocorrelation_figure(acf, errors, name),
        }
    table_summary = _print_table(metrics, dict(paper or {}))

    files = {"errors.png": summary.error_figure(table, stats, name),
             "consistency.png": summary.consistency_figure(stats, name),
             "summary.csv": table_summary, "per_frame.csv": stats,
             "metrics.json": metrics_json(metrics), **extra}  # fmt: skip
    publishing.publish(tracker, publish_dir, files, job_only={"per_frame.csv"}, publish_only={"metrics.json"},
                       flag=publish)  # fmt: skip
    return metrics

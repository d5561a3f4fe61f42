"""``+experiment=fault_matrix``: the navigation Monte Carlo under sensor faults, in `simulated` mode --
false alarms, misses, frames without detections, a detector bias, planted wrong matches -- each case
beside the fault-free baseline: does gating + adaptive R keep the filter bounded?"""

from __future__ import annotations

import logging

import matplotlib.pyplot as plt
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from trn.sim import summary
from trn.sim.montecarlo import run_trials
from trn.sim.setup import build_monte_carlo, trial_folder
from trn.workflow import publish as publishing

log = logging.getLogger(__name__)


def run(cfg: DictConfig, tracker, cases: dict, diverged_factor: float, n_trials: int, n_jobs: int, seed: int,
        frames: int | None, initial_error: dict, altimeter_sigma_m: float | None, steady_fraction: float,
        converged_m: float, publish_dir: str | None, progress: bool, paper: dict | None,
        error_correlation_time_s: float | None = None, publish: bool | None = None,
        **truths) -> dict[str, float]:  # fmt: skip
    # error_correlation_time_s (monte_carlo.yaml's): only the bound uses it, and the fault matrix reports none.
    # The settings and their defaults: conf/task/fault_matrix.yaml (and monte_carlo.yaml under it).
    if instantiate(cfg.measurement).needs_images:
        raise ValueError("fault_matrix injects faults into the simulated detector: use measurement=simulated")
    # truths: monte_carlo.yaml's realizations, dispersions and attitude / catalog / intrinsics errors
    setup = {
        "seed": seed,
        "frames": frames,
        "initial_error": initial_error,
        "altimeter_sigma_m": altimeter_sigma_m,
        **truths,
        "realizations": int(truths.get("realizations") or n_trials),
    }
    rows, curves = [], {}
    for name, faults in cases.items():
        case = cfg.copy()
        OmegaConf.set_struct(case, False)
        case.measurement = OmegaConf.merge(cfg.measurement, faults or {})
        mc, _ = build_monte_carlo(case, **setup, bounds=False)  # the fault matrix reports no bound
        table, _ = run_trials(mc, int(n_trials), trial_folder(case, setup, f"fault_matrix-{name}"), n_jobs, progress)
        stats = summary.per_frame(table)
        m = summary.summarize(table, stats, steady_fraction, converged_m)
        last = summary.last_rows(table)
        rows.append({"case": name, "faults": OmegaConf.to_container(faults) if faults else {},
                     "final_pos_mean_m": m["final_pos_mean_m"], "final_pos_max_m": last["err_pos"].max(),
                     "peak_pos_mean_m": table.groupby("trial")["err_pos"].max().mean(),
                     "steady_pos_mean_m": m["steady_pos_mean_m"], "matches_per_frame": m["matches_per_frame"],
                     "correct_match_fraction": m["correct_match_fraction"],
                     "unhealthy_trials": int(m["diverged_trials"])})  # fmt: skip
        curves[name] = stats
        log.info("fault case %s: final 3D error %.1f m", name, rows[-1]["final_pos_mean_m"])
    df = pd.DataFrame(rows)
    base = float(df.loc[df["case"] == "baseline", "final_pos_mean_m"].iloc[0]) if "baseline" in cases else float("nan")
    df["vs_baseline"] = df["final_pos_mean_m"] / base
    df["bounded"] = (df["vs_baseline"] <= diverged_factor) & (df["unhealthy_trials"] == 0)
    print(f"\nfault matrix: {int(n_trials)} trials per case; bounded = final 3D error within {diverged_factor:g}x "
          "the fault-free case and no trial lost")  # fmt: skip
    cols = ["case", "final_pos_mean_m", "peak_pos_mean_m", "steady_pos_mean_m", "vs_baseline", "matches_per_frame",
            "correct_match_fraction", "bounded"]  # fmt: skip
    print(df[cols].to_string(index=False, float_format=lambda v: f"{v:.3f}" if abs(v) < 10 else f"{v:.1f}"))
    fig, ax = plt.subplots(figsize=(10, 5))
    for name, stats in curves.items():
        ax.plot(stats["t"], stats["mean_pos"], lw=2 if name == "baseline" else 1, label=name,
                color="k" if name == "baseline" else None)  # fmt: skip
    ax.set(yscale="log", xlabel="time (s)", ylabel="mean 3D position error (m)", title="fault matrix")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    publishing.publish(tracker, publish_dir, {"table.csv": df, "errors.png": fig}, flag=publish)
    metrics = {f"{r['case']}_final_pos_mean_m": float(r["final_pos_mean_m"]) for r in rows}
    metrics["bounded_cases"] = float(df["bounded"].sum())
    metrics["cases"] = float(len(df))
    return metrics

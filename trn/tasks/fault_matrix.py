"""``+experiment=fault_matrix``: the navigation Monte Carlo under sensor faults, in `simulated` mode --
false alarms, misses, frames without detections, a detector bias, planted wrong matches -- each case
beside the fault-free baseline: does gating + adaptive R keep the filter bounded?"""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from hydra.core.hydra_config import HydraConfig  # noqa: E402
from omegaconf import DictConfig, OmegaConf  # noqa: E402

from trn.sim import summary  # noqa: E402
from trn.sim.montecarlo import run_trials  # noqa: E402
from trn.tasks.monte_carlo import _trial_folder, build_monte_carlo  # noqa: E402

log = logging.getLogger(__name__)


def run(cfg: DictConfig, tracker, cases: dict, diverged_factor: float = 3.0, n_trials: int = 20, n_jobs: int = -1,
        publish_dir: str | None = None, progress: bool = True, **_mc) -> dict[str, float]:  # fmt: skip
    if cfg.measurement.get("_target_", "") != "trn.sim.sources.SimulatedSource":
        raise ValueError("fault_matrix injects faults into the simulated detector: use measurement=simulated")
    rows, curves = [], {}
    for name, faults in cases.items():
        case = cfg.copy()
        OmegaConf.set_struct(case, False)
        case.measurement = OmegaConf.merge(cfg.measurement, faults or {})
        mc, _ = build_monte_carlo(case)
        table, _ = run_trials(mc, int(n_trials), _trial_folder(case, OmegaConf.to_container(
            case.data.datasets.trajectory, resolve=True), f"fault_matrix-{name}"), n_jobs, progress)  # fmt: skip
        stats = summary.per_frame(table)
        last = table.sort_values("frame").groupby("trial").tail(1)
        rows.append({"case": name, "faults": OmegaConf.to_container(faults) if faults else {},
                     "final_pos_mean_m": last["err_pos"].mean(), "final_pos_max_m": last["err_pos"].max(),
                     "peak_pos_mean_m": table.groupby("trial")["err_pos"].max().mean(),
                     "steady_pos_mean_m": stats["mean_pos"].iloc[int(len(stats) * 0.8):].mean(),
                     "matches_per_frame": table["used"].mean(),
                     "correct_match_fraction": table["correct"].clip(lower=0).sum() / max(1.0, table["used"].sum()),
                     "unhealthy_trials": int((last["frame"] < len(stats) - 1).sum())})  # fmt: skip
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
    out = Path(HydraConfig.get().runtime.output_dir) if HydraConfig.initialized() else Path.cwd()
    for target in [out] + ([Path(publish_dir)] if publish_dir else []):
        target.mkdir(parents=True, exist_ok=True)
        df.to_csv(target / "table.csv", index=False)
        fig.savefig(target / "errors.png", dpi=110)
    if publish_dir:
        tracker.set_tags({"trn.published": "1", "trn.publish_dir": str(publish_dir)})
    tracker.log_artifact(out / "table.csv")
    tracker.log_figure(fig, "errors.png")
    plt.close(fig)
    metrics = {f"{r['case']}_final_pos_mean_m": float(r["final_pos_mean_m"]) for r in rows}
    metrics["bounded_cases"] = float(df["bounded"].sum())
    metrics["cases"] = float(len(df))
    return metrics

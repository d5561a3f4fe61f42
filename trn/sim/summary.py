"""Monte Carlo statistics and figures: per-frame mean / RMS / 3-sigma envelopes, NEES against its
chi-square band, the Cramer-Rao bound on the same axes, and a one-line-per-metric summary."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from scipy.stats import chi2

from trn.sim.montecarlo import LOCAL_COLUMNS

BOUND_LABELS = {
    "pcrb": "PCRB: truth dynamics, no process noise, white pixel errors",
    "pcrb_ar1": "PCRB: as above, AR(1) pixel errors (R inflated over a crater's track)",
    "pcrb_corr": "PCRB: as above, crater bias + drift, catalog errors, common offsets + drift, boresight turn",
    "pcrb_field": "PCRB: white pixel errors, the field beyond the filter's unknown (Gauss-Markov)",
}


def bound_curves(B: np.ndarray, x_true: np.ndarray, prefix: str = "pcrb") -> pd.DataFrame:
    """sqrt of the bound's position (3D, horizontal, altitude) and velocity variances per frame, as
    columns `{prefix}_pos`, `_horiz`, `_alt`, `_vel`."""
    up = x_true[:, 3:] / np.linalg.norm(x_true[:, 3:], axis=1, keepdims=True)
    Prr = B[:, 3:, 3:]
    var_up = np.einsum("ni,nij,nj->n", up, Prr, up)
    tr = np.trace(Prr, axis1=1, axis2=2)
    return pd.DataFrame({
        f"{prefix}_pos": np.sqrt(tr), f"{prefix}_horiz": np.sqrt(np.maximum(tr - var_up, 0)),
        f"{prefix}_alt": np.sqrt(var_up), f"{prefix}_vel": np.sqrt(np.trace(B[:, :3, :3], axis1=1, axis2=2)),
    })  # fmt: skip


def pooled_bound_curves(curves: list[pd.DataFrame]) -> pd.DataFrame:
    """The bound curves of several truths (each from `bound_curves`) pooled frame by frame as the trials' RMS
    error pools those truths: the root of the mean of their variances (equal weights: trial i flies truth
    i mod K, so the truths are flown equally often up to one trial)."""
    if len(curves) == 1:
        return curves[0]
    n = min(len(c) for c in curves)
    stacked = np.stack([c.iloc[:n].to_numpy() ** 2 for c in curves])
    return pd.DataFrame(np.sqrt(stacked.mean(axis=0)), columns=curves[0].columns)


def per_frame(table: pd.DataFrame) -> pd.DataFrame:
    """Across the trials alive at each frame: mean and RMS errors, mean 3-sigma, mean NEES and its 95 % band,
    matches, the fraction of trials whose gate was bypassed (`regated`). A trial that stopped (diverged or
    unhealthy) leaves the later frames' statistics: `trials_alive` says over how many trials each frame's
    numbers are."""
    t = table.assign(
        abs_alt=table["err_alt"].abs(), correct_frac=table["correct"] / table["used"].where(table["used"] > 0)
    )
    g = t.groupby("frame")
    rms = lambda s: float(np.sqrt(np.nanmean(np.square(s)))) if s.notna().any() else np.nan  # noqa: E731
    out = pd.DataFrame({"t": g["t"].first()})
    out["trials_alive"] = g["err_pos"].count()
    for q in ("pos", "horiz", "vel"):
        out[f"mean_{q}"] = g[f"err_{q}"].mean()
        out[f"rms_{q}"] = g[f"err_{q}"].agg(rms)
        out[f"sig3_{q}"] = g[f"sig3_{q}"].mean()
    out["mean_alt"] = g["abs_alt"].mean()
    out["rms_alt"] = g["err_alt"].agg(rms)
    out["sig3_alt"] = g["sig3_alt"].mean()
    out["nees"] = g["nees"].mean()
    for part in ("pos", "vel", "alt"):  # the position's, velocity's and radial NEES (3, 3 and 1 dof)
        if f"nees_{part}" in t:
            out[f"nees_{part}"] = g[f"nees_{part}"].mean()
    for c in LOCAL_COLUMNS:  # along the local axes (up, along track, cross track): signed errors and NEES
        if c in t:
            out[c] = g[c].mean()
    # The band of a mean over the trials whose NEES is defined at this frame (the alive ones, less a trial's
    # unhealthy last frame), not over every trial started.
    out["nees_lo"], out["nees_hi"] = nees_band(g["nees"].count().to_numpy())
    out["matched"] = g["matched"].mean()
    out["used"] = g["used"].mean()
    out["correct_frac"] = g["correct_frac"].mean()
    out["regated_fraction"] = g["regated"].mean() if "regated" in t else np.nan
    return out.reset_index()


def nees_band(n_trials, dof: int = 6, probability: float = 0.95):
    """Two-sided band of the mean NEES over n_trials consistent trials (an array of counts gives arrays;
    NaN where no trial counts)."""
    n = np.asarray(n_trials, dtype=float)
    a = (1 - probability) / 2
    with np.errstate(divide="ignore", invalid="ignore"):
        n = np.where(n > 0, n, np.nan)
        lo, hi = chi2.ppf(a, dof * n) / n, chi2.ppf(1 - a, dof * n) / n
    return (float(lo), float(hi)) if lo.ndim == 0 else (lo, hi)


def last_rows(table: pd.DataFrame) -> pd.DataFrame:
    """Each trial's last computed frame: the final one, or where a diverged or unhealthy trial stopped
    (its later rows are NaN)."""
    return table.dropna(subset=["err_pos"]).sort_values("frame").groupby("trial").tail(1)


def summarize(table: pd.DataFrame, stats: pd.DataFrame, steady_fraction: float = 0.2,
              converged_m: float = 500.0) -> dict[str, float]:  # fmt: skip
    """The Monte Carlo's headline numbers. `final_*` are over each trial's last computed frame (a trial that
    stopped counts with the error it stopped at), `final_*_converged_*` over the converged trials only;
    `converged_fraction`: trials that reached the last frame with a final 3D error under `converged_m`;
    `lock_loss_fraction` = 1 - converged_fraction: trials that stopped (diverged past the trial's limit or
    unhealthy: `diverged_trials`) or ended at or above `converged_m`. The steady state is the last
    `steady_fraction` of the frames; per-frame numbers are over the trials alive there (`stats.trials_alive`).
    `realizations`: distinct truth trajectories (column `realization`; one when the table has none);
    `between_realization_std_m`: the std (ddof 1) over realizations of each one's steady-state mean 3D error,
    NaN with one realization. `regated_fraction`: computed trial-frames whose gate was bypassed."""
    n_trials = int(table["trial"].nunique())
    last = last_rows(table)
    first = table[table["frame"] == 0]
    n = len(stats)
    first_steady = int(n * (1 - steady_fraction))
    steady = stats.iloc[first_steady:]
    converged = last[(last["err_pos"] < converged_m) & (last["frame"] == n - 1)]
    converged_fraction = len(converged) / n_trials
    lo, hi = stats["nees_lo"], stats["nees_hi"]
    valid = stats["nees"].notna()
    rms = lambda s: float(np.sqrt(np.mean(np.square(s)))) if len(s) else np.nan  # noqa: E731
    m = {
        "trials": float(n_trials),
        "frames": float(n),
        "initial_pos_mean_m": float(first["err_pos_prior"].mean()),
        "final_pos_mean_m": float(last["err_pos"].mean()),
        "final_pos_rms_m": rms(last["err_pos"]),
        "final_horiz_mean_m": float(last["err_horiz"].mean()),
        "final_alt_mean_m": float(last["err_alt"].abs().mean()),
        "final_vel_mean_mps": float(last["err_vel"].mean()),
        "final_pos_mean_converged_m": float(converged["err_pos"].mean()),
        "final_pos_rms_converged_m": rms(converged["err_pos"]),
        "final_horiz_mean_converged_m": float(converged["err_horiz"].mean()),
        "final_alt_mean_converged_m": float(converged["err_alt"].abs().mean()),
        "final_vel_mean_converged_mps": float(converged["err_vel"].mean()),
        "final_trials_alive": float(stats["trials_alive"].iloc[-1]),
        "steady_pos_mean_m": float(steady["mean_pos"].mean()),
        "steady_horiz_mean_m": float(steady["mean_horiz"].mean()),
        "steady_alt_mean_m": float(steady["mean_alt"].mean()),
        "steady_vel_mean_mps": float(steady["mean_vel"].mean()),
        "steady_sig3_pos_m": float(steady["sig3_pos"].mean()),
        "converged_fraction": converged_fraction,
        "lock_loss_fraction": 1.0 - converged_fraction,
        "diverged_trials": float((last["frame"] < n - 1).sum()),
        "nees_in_band_fraction": float(((stats["nees"] >= lo) & (stats["nees"] <= hi))[valid].mean()),
        # beside the whole run (the headline): the steady state alone, where the transient is over
        "steady_nees_in_band_fraction": float(
            ((steady["nees"] >= steady["nees_lo"]) & (steady["nees"] <= steady["nees_hi"]))[
                steady["nees"].notna()
            ].mean()
        ),
        "steady_nees_mean": float(steady["nees"].mean()),
        **{
            f"steady_nees_{part}_mean": float(steady[f"nees_{part}"].mean())
            for part in ("pos", "vel", "alt")
            if f"nees_{part}" in steady
        },  # fmt: skip
        **{f"steady_{c}_mean": float(steady[c].mean()) for c in LOCAL_COLUMNS if c in steady},
        "inside_3sigma_fraction": inside_3sigma_fraction(table),
        "steady_nis_per_dof": steady_nis_per_dof(table, first_steady),
        "matches_per_frame": float(table["used"].mean()),
        "correct_match_fraction": float(table["correct"].clip(lower=0).sum() / max(1.0, table["used"].sum())),
        "regated_fraction": regated_fraction(table),
        **realization_spread(table, first_steady),
        "nees_in_band_fraction_one_per_truth": nees_in_band_one_per_truth(table),
        **shared_error_sem(table, first_steady),
        **nees_after_clean_matches(table, first_steady),
    }
    if "pcrb_pos" in stats:
        m["pcrb_final_pos_m"] = float(stats["pcrb_pos"].iloc[-1])
        m["pcrb_steady_pos_m"] = float(steady["pcrb_pos"].mean())
        m["pcrb_final_vel_mps"] = float(stats["pcrb_vel"].iloc[-1])
        m["steady_rms_pos_m"] = float(np.sqrt(np.mean(np.square(steady["rms_pos"]))))
        m["steady_rms_over_pcrb"] = m["steady_rms_pos_m"] / m["pcrb_steady_pos_m"]
    for prefix, name in (("pcrb_corr", "correlated"), ("pcrb_ar1", "ar1"), ("pcrb_field", "field")):
        if f"{prefix}_pos" in stats:
            m[f"pcrb_{name}_steady_pos_m"] = float(steady[f"{prefix}_pos"].mean())
            if "steady_rms_pos_m" in m:
                m[f"steady_rms_over_pcrb_{name}"] = m["steady_rms_pos_m"] / m[f"pcrb_{name}_steady_pos_m"]
    return m


def shared_error_sem(table: pd.DataFrame, first_frame: int) -> dict[str, float]:
    """`steady_err_<part>_<axis>_sem`: the standard error, over truths, of each truth's steady-state mean signed
    error along a local axis (trials of one truth share its detections, so the truths are the independent
    samples). A `steady_err_..._mean` several of these from zero is a bias the trials share, which no filter
    covariance of a zero-mean error describes. NaN with fewer than two truths."""
    cols = [c for c in LOCAL_COLUMNS if c.startswith("err_") and c in table]
    if not cols:
        return {}
    steady = table[table["frame"] >= first_frame]
    key = steady["realization"] if "realization" in steady else steady["trial"]
    per_truth = steady.groupby(key)[cols].mean()
    k = len(per_truth)
    return {f"steady_{c}_sem": float(per_truth[c].std(ddof=1) / np.sqrt(k)) if k > 1 else np.nan for c in cols}


def nees_in_band_one_per_truth(table: pd.DataFrame) -> float:
    """`nees_in_band_fraction` over one trial per truth (trial i flies truth i mod K, so trials 0..K-1): the
    band of a mean assumes independent trials, and trials flying the same truth share its detections. The
    same number as over all trials when each trial has its own truth."""
    if "realization" not in table:
        return float("nan")
    sub = table[table["trial"] < table["realization"].nunique()]
    stats = per_frame(sub)
    valid = stats["nees"].notna()
    return float(((stats["nees"] >= stats["nees_lo"]) & (stats["nees"] <= stats["nees_hi"]))[valid].mean())


def nees_after_clean_matches(table: pd.DataFrame, first_frame: int, window: int = 60) -> dict[str, float]:
    """Where the NEES excess comes from, when the simulation knows each match's true crater: the steady-state
    NEES over the trial-frames whose last `window` frames used right associations only, and at least one
    (`steady_nees_clean_mean`), over those with a wrong one among them (`steady_nees_after_wrong_mean`), the
    share of trial-frames that are clean, and the share with no association used at all in the window
    (`steady_unfed_fraction`: a trial that lost every fix is neither clean nor after a wrong match). A filter
    consistent but for its wrong matches has ~6 in the first."""
    if not {"used", "correct", "nees"} <= set(table.columns):
        return {}
    t = table.sort_values(["trial", "frame"])
    used = t["used"].clip(lower=0)
    wrong = (used - t["correct"].clip(lower=0)).clip(lower=0)
    recent_wrong, recent_used = (
        s.groupby(t["trial"]).transform(lambda v: v.rolling(window, min_periods=1).sum()) for s in (wrong, used)
    )
    steady = (t["frame"] >= first_frame) & t["nees"].notna()
    clean = steady & (recent_wrong == 0) & (recent_used > 0)
    after_wrong = steady & (recent_wrong > 0)
    unfed = steady & (recent_used == 0)
    nan = float("nan")

    def share(mask: pd.Series) -> float:
        return float(mask.sum() / steady.sum()) if steady.any() else nan

    return {
        "steady_nees_clean_mean": float(t.loc[clean, "nees"].mean()) if clean.any() else nan,
        "steady_nees_after_wrong_mean": float(t.loc[after_wrong, "nees"].mean()) if after_wrong.any() else nan,
        "steady_clean_fraction": share(clean),
        "steady_unfed_fraction": share(unfed),
    }


def regated_fraction(table: pd.DataFrame) -> float:
    """Fraction of the computed trial-frames (a trial's rows up to where it stopped) in which the absolute
    residual gate refused most pairs and the navigator gated against their common residual instead; NaN for
    a table without the column (trials written before it was recorded)."""
    if "regated" not in table:
        return float("nan")
    ran = table["err_pos"].notna()
    return float(table.loc[ran, "regated"].mean()) if ran.any() else float("nan")


def realization_spread(table: pd.DataFrame, first_steady: int) -> dict[str, float]:
    """`realizations` (distinct values of the column `realization`: which truth trajectory a trial flew; a
    table without it is one truth) and `between_realization_std_m`: the std (ddof 1) over realizations of
    each one's steady-state mean 3D error -- per frame the mean over its alive trials, then the mean over the
    steady frames, as `steady_pos_mean_m` -- NaN with fewer than two."""
    if "realization" not in table:
        return {"realizations": 1.0, "between_realization_std_m": float("nan")}
    steady = table[(table["frame"] >= first_steady) & table["err_pos"].notna()]
    per = steady.groupby(["realization", "frame"])["err_pos"].mean().groupby(level="realization").mean()
    k = int(table["realization"].nunique())
    return {"realizations": float(k), "between_realization_std_m": float(per.std(ddof=1)) if k > 1 else float("nan")}


def steady_nis_per_dof(table: pd.DataFrame, first_frame: int) -> float:
    """Crater-update NIS per degree of freedom (2 per crater used), pooled over trials from `first_frame`:
    ~1 when the innovations match their predicted covariance (before any adaptive inflation of R)."""
    t = table[(table["frame"] >= first_frame) & (table["used"] > 0)]
    return float(t["nis"].sum() / (2 * t["used"]).sum()) if len(t) else float("nan")


def inside_3sigma_fraction(table: pd.DataFrame) -> float:
    """Fraction of trial-frames whose 3D position error lies inside the filter's own 3-sigma (3 sqrt(tr P_rr))."""
    ok = table["err_pos"].notna() & table["sig3_pos"].notna()
    return float((table.loc[ok, "err_pos"] <= table.loc[ok, "sig3_pos"]).mean()) if ok.any() else float("nan")


def error_figure(table: pd.DataFrame, stats: pd.DataFrame, title: str, max_lines: int = 100):
    """Every run faint, mean and RMS bold, mean 3-sigma envelope, Cramer-Rao bound: 3D / horizontal /
    altitude position and velocity."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 9), sharex=True)
    panels = [("pos", "3D position error (m)"), ("horiz", "horizontal error (m)"), ("alt", "altitude error |.| (m)"),
              ("vel", "3D velocity error (m/s)")]  # fmt: skip
    trials = table["trial"].unique()[:max_lines]
    sub = table[table["trial"].isin(trials)]
    for ax, (q, label) in zip(axes.ravel(), panels, strict=True):
        col = "err_alt" if q == "alt" else f"err_{q}"
        for _, run in sub.groupby("trial"):
            ax.plot(run["t"], run[col].abs(), color="0.6", lw=0.4, alpha=0.35)
        ax.plot(stats["t"], stats[f"mean_{q}"], color="C0", lw=2, label="mean")
        ax.plot(stats["t"], stats[f"rms_{q}"], color="C1", lw=2, label="RMS")
        ax.plot(stats["t"], stats[f"sig3_{q}"], color="C3", lw=1.5, ls="--", label="3σ (filter, mean)")
        for (prefix, bound), ls, color in zip(
            BOUND_LABELS.items(), (":", "-.", "-", "--"), ("k", "k", "C2", "C4"), strict=True
        ):
            if f"{prefix}_{q}" in stats:
                ax.plot(stats["t"], stats[f"{prefix}_{q}"], color=color, lw=1.5, ls=ls,
                        label=f"{bound} (RMS over the truths)")  # fmt: skip
        ax.set_yscale("log")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("time (s)")
    # One legend under the panels: inside one, its seven entries hid that panel's curves.
    fig.legend(*axes[0, 0].get_legend_handles_labels(), loc="lower center", ncol=2, fontsize=8, frameon=False)
    alive = table.loc[table["frame"] == table["frame"].max(), "err_pos"].notna().sum()
    fig.suptitle(f"{title}: {table['trial'].nunique()} trials, {alive} alive at the last frame")
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    return fig


def consistency_figure(stats: pd.DataFrame, title: str):
    """Mean NEES against its 95% band (per frame, for the trials alive there), the matches used per frame,
    and the trials alive and the fraction of them whose gate was bypassed."""
    fig, (a1, a2, a3) = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    alive = stats["trials_alive"]
    n_label = f"{int(alive.iloc[0])} trials"
    if alive.iloc[-1] < alive.iloc[0]:
        n_label += f", {int(alive.iloc[-1])} alive at the end"
    a1.plot(stats["t"], stats["nees"], color="C0", lw=1, label=f"mean NEES ({n_label})")
    a1.fill_between(stats["t"], stats["nees_lo"], stats["nees_hi"], color="C2", alpha=0.25, lw=0,
                    label="95% χ² band of the trials alive")  # fmt: skip
    a1.axhline(6, color="C2", lw=1)
    a1.set_yscale("log")
    a1.set_ylabel("NEES (6 states)")
    a1.legend(fontsize=8)
    a2.plot(stats["t"], stats["used"], color="C0", label="matches used (mean)")
    a2.plot(stats["t"], stats["used"] * stats["correct_frac"], color="C2", label="of which correct")
    a2.set_ylabel("craters per frame")
    a2.legend(fontsize=8)
    a3.plot(stats["t"], alive, color="C0", label="trials alive")
    a3.set_ylabel("trials alive")
    a3.set_ylim(0, max(1, alive.max()) * 1.05)
    b3 = a3.twinx()
    b3.plot(stats["t"], stats["regated_fraction"], color="C3", lw=0.8, label="regated (fraction of alive)")
    b3.set_ylim(0, 1)
    b3.set_ylabel("regated fraction")
    a3.legend(*[sum(p, []) for p in zip(a3.get_legend_handles_labels(), b3.get_legend_handles_labels(), strict=True)],
              fontsize=8)  # fmt: skip
    a3.set_xlabel("time (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return fig


def autocorrelation_figure(acf: pd.DataFrame, errors: dict, name: str):
    """The detector's pooled error autocorrelation along the tracks, beside its AR(1) fit."""
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(acf["lag"], acf["rho"], "o-", ms=3, label="measured (pooled over craters and axes)")
    tau = errors.get("error_correlation_time_s", np.nan)
    if np.isfinite(tau) and tau > 0:
        ax.plot(acf["lag"], np.exp(-acf["lag"] / tau), "--", label=f"AR(1), tau = {tau:.1f} s")
    ax.axhline(0, color="k", lw=0.5)
    ax.set_xlabel("lag (frames)")
    ax.set_ylabel("autocorrelation of the pixel error")
    ax.set_title(f"{name}: detector error along the track (robust sigma {errors['error_sigma_robust_px']:.2f} px)")
    ax.legend()
    fig.tight_layout()
    return fig

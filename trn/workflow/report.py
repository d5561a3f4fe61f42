"""`make report`: each paper experiment's README, written from the MLflow store -- what it reproduces, the
command, the paper's number beside trn's latest (with the run it came from), and its figures. Numbers in
these READMEs are never typed by hand; rerun the experiment, then `make report`."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from trn.workflow.report_notes import (  # the prose, apart from the tables
    CHARACTERIZE_NOTES,
    ERROR_MODEL_NOTES,
    EVAL_DETECTOR_MOON_NOTES,
    EVAL_DETECTOR_NOTES,
    EVAL_DETECTOR_REAL_NOTES,
    EVAL_DETECTOR_SENSED_NOTES,
    EVAL_REAL_MOON_NOTES,
    FIELD_REALIZATION_NOTES,
    FIT_LEAN_NOTES,
    GUARDED_SESSION15_NOTES,
    GUARDED_SWITCH_NOTES,
    KNOWN_FIELD_SWITCH_NOTES,
    MC_1KM_GUARDED_PREDECESSOR,
    MC_1KM_SWITCH_NOTES,
    MC_5KM_MOON_NOTES,
    MC_5KM_PREDECESSOR,
    MC_5KM_SENSED_NOTES,
    MC_5KM_SWITCH_NOTES,
    ORTHO_SWITCH_NOTES,
    RADIAL_PULL_NOTES,
    SESSION17_NOTES,
    SESSION18_NOTES,
    SESSION19_BARE_NOTES,
    SESSION19_CATALOG_NOTES,
    SESSION19_GUARDED_NOTES,
    SESSION19_MC5KM_NOTES,
    SESSION20_GUARDED_NOTES,
    SESSION21_GUARDED_NOTES,
    SESSION22_GUARDED_NOTES,
    SESSION23_GUARDED_NOTES,
    SESSION23_MC5KM_NOTES,
    SPREAD_NOTES,
    TRUTH_NOTES,
    WHITE_Q_NOTES,
    WHITE_SWITCH_NOTES,
)


@dataclass
class Row:
    label: str
    metric: str
    paper: str = ""
    fmt: str = "{:.1f}"


@dataclass
class Report:
    name: str  # the MLflow experiment (the config's `name`)
    title: str
    reproduces: str
    command: str
    rows: list[Row]
    figures: list[str] = field(default_factory=list)
    notes: str = ""


#: Where the filter's overconfidence sits: the NEES of the state's parts on their own.
NEES_PART_ROWS = [
    Row("steady-state NEES of the position alone (mean; 3 expected)", "steady_nees_pos_mean", fmt="{:.2f}"),
    Row("steady-state NEES of the velocity alone (mean; 3 expected)", "steady_nees_vel_mean", fmt="{:.2f}"),
    Row("steady-state NEES of the radial position alone (mean; 1 expected)", "steady_nees_alt_mean", fmt="{:.2f}"),
    *[
        Row(
            f"steady-state NEES of the {what}, {label} alone (mean; 1 expected)",
            f"steady_nees_{part}_{axis}_mean",
            fmt="{:.2f}",
        )
        for part, what in (("pos", "position"), ("vel", "velocity"))
        for axis, label in (("along", "along track"), ("cross", "cross track"))
    ],
    Row("steady-state NEES of the radial velocity alone (mean; 1 expected)", "steady_nees_vel_up_mean", fmt="{:.2f}"),
    *[
        row
        for axis, label in (("up", "radial"), ("along", "along track"), ("cross", "cross track"))
        for row in (
            Row(
                f"steady-state velocity error {label}, mean over trials (m/s; a bias the trials share)",
                f"steady_err_vel_{axis}_mean",
                fmt="{:+.3f}",
            ),
            Row(f"  {label}: its standard error over truths (m/s)", f"steady_err_vel_{axis}_sem", fmt="{:.3f}"),
        )
    ],
    Row(
        "steady-state NEES, trial-frames whose last 60 frames used right matches only, and some (mean; 6 expected)",
        "steady_nees_clean_mean",
        fmt="{:.2f}",
    ),
    Row(
        "steady-state NEES, trial-frames with a wrong match in the last 60 (mean)",
        "steady_nees_after_wrong_mean",
        fmt="{:.2f}",
    ),
    Row(
        "trial-frames whose last 60 frames used right matches only, and some (fraction of the steady state)",
        "steady_clean_fraction",
        fmt="{:.3f}",
    ),
    Row(
        "trial-frames that used no match in the last 60 frames (fraction of the steady state)",
        "steady_unfed_fraction",
        fmt="{:.3f}",
    ),
]

#: What the truths' gravity is and what the filter makes of it (every Monte Carlo's table).
GRAVITY_MODEL_ROWS = [
    Row("truth gravity: GRGM900C to degree", "truth_gravity_degree", fmt="{:.0f}"),
    Row("truths' start spread: along-track phase, width (deg)", "spread_arg_lat0_width_deg", fmt="{:.0f}"),
    Row("truths' start spread: node, width (deg)", "spread_raan_width_deg", fmt="{:.0f}"),
    Row("filter: its own gravity, GRGM900C to degree (0: point mass)", "filter_gravity_degree", fmt="{:.0f}"),
    Row(
        "filter: Gauss-Markov acceleration sigma, rms over the axes (m/s^2, fitted: auto)",
        "filter_acceleration_sigma_mps2",
        fmt="{:.2e}",
    ),
    *(
        Row(
            f"filter: Gauss-Markov acceleration sigma {name} (m/s^2)",
            f"filter_acceleration_sigma_{axis}_mps2",
            fmt="{:.2e}",
        )
        for axis, name in (("up", "up"), ("along", "along track"), ("cross", "cross track"))
    ),
    Row("filter: Gauss-Markov acceleration correlation time (s)", "filter_acceleration_time_s", fmt="{:.0f}"),
]

#: Beside each Monte Carlo's headline: lock loss, the converged trials alone, the truths flown, the gate bypass.
MC_STAT_ROWS = [
    Row("lock lost (fraction: stopped, or final error above the limit)", "lock_loss_fraction", fmt="{:.3f}"),
    Row("final 3D position error of the converged runs (m, mean)", "final_pos_mean_converged_m"),
    Row("truth realizations", "realizations", fmt="{:.0f}"),
    Row("std between realizations of the steady-state 3D error (m)", "between_realization_std_m"),
    Row("gate bypassed, regated (fraction of trial-frames)", "regated_fraction", fmt="{:.3f}"),
    Row("3D error inside the filter's 3 sigma (fraction of trial-frames)", "inside_3sigma_fraction", fmt="{:.3f}"),
    Row("NEES inside its 95% band (fraction of frames)", "nees_in_band_fraction", fmt="{:.2f}"),
    Row(
        "NEES inside its 95% band, one trial per truth (fraction of frames; independent trials)",
        "nees_in_band_fraction_one_per_truth",
        fmt="{:.2f}",
    ),
    Row(
        "NEES inside its 95% band over the steady state alone (fraction of its frames)",
        "steady_nees_in_band_fraction",
        fmt="{:.2f}",
    ),
    Row("steady-state NEES (mean; 6 expected)", "steady_nees_mean", fmt="{:.2f}"),
    *NEES_PART_ROWS,
    Row("steady-state NIS per degree of freedom (1 expected)", "steady_nis_per_dof", fmt="{:.2f}"),
    Row("Cramer-Rao bound with AR(1) errors of the measured correlation time (m)", "pcrb_ar1_steady_pos_m"),
    Row(
        "Cramer-Rao bound with the measured error model: crater bias + drift, catalog errors, common pointing + "
        "detector offsets, shared drift, the boresight turn (m)",
        "pcrb_correlated_steady_pos_m",
    ),
    Row("steady-state RMS 3D error / that correlated bound", "steady_rms_over_pcrb_correlated", fmt="{:.2f}"),
    Row(
        "Cramer-Rao bound with white errors and the field beyond the filter's unknown (m; Gauss-Markov, the "
        "filter's fitted sigma and tau)",
        "pcrb_field_steady_pos_m",
    ),
    *GRAVITY_MODEL_ROWS,
    Row("attitude error, cross-boresight 1 sigma (arcsec: tracker noise + misalignment)", "attitude_sigma_arcsec"),
    Row("catalog position error, 1 sigma per axis (m)", "catalog_sigma_m"),
    Row(
        "detector error along the tracks (the fixes the matcher takes at the true state, craters the filter "
        "predicts): robust sigma (px)",
        "error_sigma_robust_px",
        fmt="{:.3f}",
    ),
    Row("detector error beyond 2 px (fraction of those fixes)", "error_beyond_2px_fraction", fmt="{:.3f}"),
    Row("detector error: lag-1 autocorrelation", "error_lag1_correlation", fmt="{:.3f}"),
    Row("detector error: AR(1) correlation time (s)", "error_correlation_time_s"),
    Row(
        "detector error per crater: bias at its first fix, 1 sigma per axis (px; bias + drift + white, 2 px gate)",
        "drift_bias_sigma_px",
        fmt="{:.3f}",
    ),
    Row(
        "detector error per crater: drift while it crosses the image, 1 sigma per axis (px/s)",
        "drift_sigma_pxps",
        fmt="{:.4f}",
    ),
    Row(
        "detector error: white rest, 1 sigma per axis, inflated for its few frames of memory (px)",
        "drift_white_sigma_px",
        fmt="{:.3f}",
    ),
    Row(
        "detector error per crater: mean drift along image x over every truth's craters (px/s)",
        "drift_mean_x_pxps",
        fmt="{:+.4f}",
    ),
    Row(
        "detector error: drift every crater of a truth shares, 1 sigma per axis over truths (px/s)",
        "drift_common_sigma_pxps",
        fmt="{:.4f}",
    ),
    Row(
        "detector error common to a frame's craters: constant offset, 1 sigma per axis, pooled (px)",
        "common_offset_px",
        fmt="{:.3f}",
    ),
    Row(
        "detector error common to a frame's craters: Gauss-Markov part, 1 sigma per axis, pooled (px)",
        "common_sigma_px",
        fmt="{:.3f}",
    ),
    Row("detector error common to a frame's craters: correlation time, pooled (s)", "common_time_s", fmt="{:.0f}"),
    *[
        Row(f"the same along image {a} alone (the filter's model): {what}", f"common_{key}_{a}_{unit}", fmt=fmt)
        for a in "xy"
        for what, key, unit, fmt in [
            ("constant offset (px)", "offset", "px", "{:.3f}"),
            ("Gauss-Markov sigma (px)", "sigma", "px", "{:.3f}"),
            ("correlation time (s)", "time", "s", "{:.0f}"),
        ]  # fmt: skip
    ],
]

#: The 1 km descent Monte Carlo's table: the paper's form and trn's guarded variant side by side.
MC_1KM_ROWS = [
    Row("initial 3D position error (m, mean)", "initial_pos_mean_m"),
    Row("steady-state 3D position error (m, mean of last 20%)", "steady_pos_mean_m", "50-100 m"),
    Row("final 3D position error (m, mean)", "final_pos_mean_m"),
    Row("final altitude error (m, mean abs)", "final_alt_mean_m"),
    Row("steady-state velocity error (m/s)", "steady_vel_mean_mps", "about 2.5 m/s", "{:.3f}"),
    Row("Cramer-Rao bound, steady-state 3D position (m)", "pcrb_steady_pos_m"),
    Row("converged runs (final error < 200 m)", "converged_fraction", fmt="{:.3f}"),
    *MC_STAT_ROWS,
    Row("matches used per frame", "matches_per_frame", fmt="{:.2f}"),
    Row("correct matches (fraction)", "correct_match_fraction", fmt="{:.3f}"),
    Row("trials per second (all cores, this run)", "trials_per_s", fmt="{:.2f}"),
]


#: The white check's table (mc_5km_white and its known-field variant).
WHITE_ROWS = [
    Row("final 3D position error (m, mean)", "final_pos_mean_m"),
    Row("steady-state 3D position error (m, mean of last 20%)", "steady_pos_mean_m"),
    Row("steady-state 3D position error (m, RMS of last 20%)", "steady_rms_pos_m"),
    Row("Cramer-Rao bound, steady-state 3D position (m), white errors, the truth's field known", "pcrb_steady_pos_m"),
    Row("steady-state RMS / bound (target <= 1.25)", "steady_rms_over_pcrb", fmt="{:.2f}"),
    Row(
        "Cramer-Rao bound, white errors, the field beyond the filter's unknown (m; Gauss-Markov, the filter's "
        "fitted sigma and tau)",
        "pcrb_field_steady_pos_m",
    ),
    Row("steady-state RMS / that bound", "steady_rms_over_pcrb_field", fmt="{:.2f}"),
    Row("NEES inside its 95% band (fraction of frames; target >= 0.85)", "nees_in_band_fraction", fmt="{:.3f}"),
    Row(
        "NEES inside its 95% band over the steady state alone (fraction of its frames)",
        "steady_nees_in_band_fraction",
        fmt="{:.3f}",
    ),
    Row("steady-state NEES (mean; 6 expected)", "steady_nees_mean", fmt="{:.2f}"),
    *NEES_PART_ROWS,
    Row("steady-state NIS per degree of freedom (1 expected)", "steady_nis_per_dof", fmt="{:.2f}"),
    Row("3D error inside the filter's 3 sigma (fraction of trial-frames)", "inside_3sigma_fraction", fmt="{:.3f}"),
    Row("truth realizations", "realizations", fmt="{:.0f}"),
    *GRAVITY_MODEL_ROWS,
]


#: The 5 km Monte Carlo's table (mc_5km, and mc_5km_sensed on the sensed world).
MC_5KM_ROWS = [
    Row("initial 3D position error (m, mean)", "initial_pos_mean_m", "5000"),
    Row("final 3D position error (m, mean)", "final_pos_mean_m", "a few hundred m"),
    Row("steady-state 3D position error (m, mean of last 20%)", "steady_pos_mean_m"),
    Row("final horizontal error (m, mean)", "final_horiz_mean_m"),
    Row("final altitude error (m, mean abs)", "final_alt_mean_m", fmt="{:.2f}"),
    Row("final velocity error (m/s, mean)", "final_vel_mean_mps", fmt="{:.3f}"),
    Row("Cramer-Rao bound, steady-state 3D position (m)", "pcrb_steady_pos_m"),
    Row("converged runs (final error < 500 m)", "converged_fraction", fmt="{:.2f}"),
    *MC_STAT_ROWS,
    Row("matches used per frame", "matches_per_frame"),
    Row("correct matches (fraction)", "correct_match_fraction", fmt="{:.3f}"),
]


#: The figures every Monte Carlo report shows.
MC_FIGURES = ["errors.png", "consistency.png", "error_autocorrelation.png"]


#: The head of a real-image score's table (task=score on nac_dev): F1, precision, recall and recall by radius bin.
REAL_SCORE_ROWS = [
    Row("F1 (6 <= r <= 60 px)", "f1", ">= 0.60 (issue 15 target)", "{:.3f}"),
    Row("precision", "precision", "", "{:.3f}"),
    Row("recall", "recall", "", "{:.3f}"),
    Row("recall, r 6-10 px", "recall_r6-10", ">= 0.50 (target)", "{:.3f}"),
    Row("recall, r 10-20 px", "recall_r10-20", ">= 0.50 (target)", "{:.3f}"),
    Row("recall, r 20-60 px", "recall_r20-60", ">= 0.50 (target)", "{:.3f}"),
]


def detector_rows(who: str, label: str, drawn: bool = False, sized: bool = False) -> list[Row]:
    """One detector's rows in an eval_detector table, its metrics prefixed `who_` (sized: with the precision
    against the false alarms of the scored sizes, which runs before 2026-12-22 lack)."""
    rows = [
        Row(f"{label}: recall (scored craters)", f"{who}_recall", "", "{:.3f}"),
        Row(f"{label}: precision", f"{who}_precision", "", "{:.3f}"),
        Row(
            f"{label}: recall, every catalog crater >= 10 px, whole rim in the frame",
            f"{who}_catalog_in_frame_recall",
            "",
            "{:.3f}",
        ),
        Row(f"{label}: precision, the same", f"{who}_catalog_in_frame_precision", "", "{:.3f}"),
    ]
    if sized:
        rows.append(Row(f"{label}: precision against the false alarms >= 10 px only", f"{who}_precision_sized", "",
                        "{:.3f}"))  # fmt: skip
    if drawn:
        rows += [
            Row(
                f"{label}: recall, every drawn crater >= 10 px, whole rim in the frame (listed or not)",
                f"{who}_drawn_in_frame_recall",
                "",
                "{:.3f}",
            ),
            Row(f"{label}: precision, the same", f"{who}_drawn_in_frame_precision", "", "{:.3f}"),
        ]
    return rows + [
        Row(f"{label}: center error, mean radial (px)", f"{who}_radial_mean_px", "", "{:.3f}"),
        Row(f"{label}: center error, std of radial (px)", f"{who}_radial_std_px", "", "{:.3f}"),
        Row(f"{label}: false alarms", f"{who}_false_alarms", "", "{:,.0f}"),
        Row(f"{label}: of them off-centre (fraction)", f"{who}_off_centre_fraction", "", "{:.3f}"),
        Row(f"{label}: images per second (this run, 2 cores)", f"{who}_images_per_s", "", "{:.1f}"),
    ]  # fmt: skip


REPORTS = [
    Report("mc_5km", "Monte Carlo from a 5 km initial error (50 trials)",
           "Sec. IV-A/B of the paper: orthographic 100 km patches along a 100 km orbit, the CNN detector, linear "
           "assignment + consensus (relaxed, then tight), altimeter sigma 1 m; initial error 5 km in a random "
           "direction, velocity 10 m/s per axis. Since 2026-12-24 on the default world (world=moonlike: the highlands "
           "saturated to Trask's equilibrium from 1 km) as a camera sees it (map=world_sensed: the sun 120 deg in "
           "azimuth, 15 deg up; blur, noise, gamma, 8 bits) with the detector for both Moons (detector=cnn_moon, "
           "models/unetpp_moon_cpu: since session 35 on a bfloat16 copy of its weights, float32 before; each frame's "
           "maps averaged with its half-turned copy's, centres refined on the rim map); until then on "
           "world=synthetic's WAC-like mosaic with the synthetic-Moon detector's int8 copy (`python -m trn.run "
           "+experiment=mc_5km world=synthetic detector=cnn_int8 task.publish=false`; its "
           "numbers in the notes). The int8 copy of the new detector was measured and refused (a tenth of the "
           "recall: experiments/quantize has the synthetic one's), so these 25,000 frames take ~16 frames/s on 2 "
           "cores. The filter's detector error model below is measured on its own detections.",
           "make mc    # = python -m trn.run +experiment=mc_5km",
           MC_5KM_ROWS,
           MC_FIGURES,
           MC_5KM_SWITCH_NOTES.strip() + "\n\n" + TRUTH_NOTES
           + " R: the paper used a fixed pixel covariance; trn models the detector's measured errors."
           + ERROR_MODEL_NOTES + MC_5KM_PREDECESSOR + SPREAD_NOTES + RADIAL_PULL_NOTES + SESSION17_NOTES
           + SESSION18_NOTES + SESSION19_CATALOG_NOTES + SESSION19_MC5KM_NOTES + SESSION23_MC5KM_NOTES),
    Report("mc_5km_white", "The filter on white pixel errors: consistency and the bound (mc_5km's truths)",
           "Not in the paper (issue 17's check): mc_5km's set-up, its GRGM900C truths spread over the band, with "
           "the simulated detector's independent white errors of the characterised sigma and no attitude, catalog "
           "or intrinsics errors, and trn's default filter (the field to degree 2, the rest as Gauss-Markov "
           "states). The filter must be consistent here -- NEES inside its 95% band on >= 85% of frames, "
           "steady-state RMS error <= 1.25x the white-error Cramer-Rao bound -- before the CNN's correlated "
           "errors enter.",
           "python -m trn.run +experiment=mc_5km_white",
           WHITE_ROWS,
           ["errors.png", "consistency.png"],
           WHITE_SWITCH_NOTES + "\n\n" + WHITE_Q_NOTES + FIELD_REALIZATION_NOTES),
    Report("mc_5km_white_known_field", "The white check with the filter knowing the truth's field",
           "Not in the paper: mc_5km_white with the filter's gravity the truth's own (GRGM900C to degree 20) and no "
           "Gauss-Markov states -- issue 17's first check as it was first posed, when truth and filter shared the "
           "point mass: the measurement side alone (linearisation, gating, R), the gravity taken out.",
           "python -m trn.run +experiment=mc_5km_white_known_field",
           WHITE_ROWS,
           ["errors.png", "consistency.png"],
           " The filter's dynamics here are the truth's: this checks the filter's measurement model, not the "
           "navigation a mission would get (mc_5km_white, and mc_5km with the CNN detector, do that)."
           + KNOWN_FIELD_SWITCH_NOTES),
    Report("mc_1km_500", "Bearing-only descent Monte Carlo from 1 km per axis (500 trials), as the paper wrote it",
           "Sec. IV-D: a 500 s descent (trn: from the apolune of a 100 x 15 km descent orbit; the paper does not state "
           "the profile), R from the characterised sigma (2-sigma bound) with adaptive scaling, the bare quadrant-"
           "spread association, no altimeter. Run with the pinhole camera (an orthographic patch cannot observe "
           "altitude; see mc_ortho_no_altimeter). Since 2026-12-24 on the default world as a camera sees it "
           "(world=moonlike, map=world_sensed) with the default detector (detector=cnn_moon), as mc_5km; until then "
           "world=synthetic's WAC-like mosaic with the synthetic-Moon network's int8 copy "
           "(conf/detector/cnn_int8.yaml; the float network until 2026-12-17). trn's guarded variant: "
           "mc_1km_500_guarded (on this world and these truths since session 30).",
           "make mc-1km    # = python -m trn.run +experiment=mc_1km_500",
           MC_1KM_ROWS,
           MC_FIGURES,
           MC_1KM_SWITCH_NOTES + "\n\n" + TRUTH_NOTES
           + " With the truths spread over the band and the filter's degree-2 field (2026-12-18, session "
           "14; experiments/mc_5km_white has why) the bare quadrant spread lost lock on 0.318 of the trials, "
           "where it lost 0.182 with every truth on one pass (git 54b194f): more of the band's terrain to "
           "mismatch on, or the filter; not analysed. Since session 15 (the Gauss-Markov sigma per local axis, the "
           "boresight turn as a state: experiments/mc_5km) it lost lock on 0.530 (published at git d5709bd): the sigma "
           "per axis did it -- with the isotropic sigma and its tau (`python -m trn.run +experiment=mc_1km_500 "
           "filter.acceleration_sigma=2.592e-4 filter.acceleration_time_s=278 filter.rotation_state=false "
           "task.publish=false`) 0.318 again; without the turn alone (`filter.rotation_state=false`) or with the "
           "old tau alone (`filter.acceleration_time_s=278`) 0.530. Not, as written then, by loosening the radius: "
           "the local-axis prior T' diag T was symmetric only to round-off, and the filter's health check (a "
           "Cholesky factor of a symmetric P) stopped at frame 0 every trial whose first frame matched nothing -- "
           "204 of the 500 here, with no altimeter to symmetrise P first. Symmetrised (2026-12-18, session 17) the "
           "bare form loses lock on 0.318 again (the row above), and its lost trials now fly to the end instead of "
           "stopping, so the steady-state rows are over all 500 trials (steady-state mean error 1,472 m, NEES 81; "
           "at git d5709bd over the 296 still flying: 538 m, 33); the converged runs' final RMS is 126 m (127 "
           "then). The guarded variant (mc_1km_500_guarded) loses lock on 0.020." + SESSION19_CATALOG_NOTES
           + SESSION19_BARE_NOTES),
    Report("mc_1km_500_guarded", "The 1 km descent Monte Carlo with trn's guards on the quadrant spread",
           "As mc_1km_500 (the paper's Sec. IV-D set-up) with the quadrant spread's guards: a pre-shift by the "
           "dominant offset for the first 10 frames, anchors walking to the nearest detection with a catalog crater "
           "in reach, a consensus check on the fixes (1.5 px from their median), one or two fixes a frame refused "
           "while the prediction's 1-sigma in the image exceeds 1 px (filter.few_fix_sigma_px); and trn's error "
           "model in the filter "
           "(r_scale 1, crater and common-offset states) where the paper's form inflates a white R by 2.",
           "make mc-1km-guarded    # = python -m trn.run +experiment=mc_1km_500_guarded",
           MC_1KM_ROWS,
           MC_FIGURES,
           TRUTH_NOTES + ERROR_MODEL_NOTES + MC_1KM_GUARDED_PREDECESSOR + SPREAD_NOTES + RADIAL_PULL_NOTES
           + GUARDED_SESSION15_NOTES + SESSION17_NOTES + SESSION18_NOTES + SESSION19_CATALOG_NOTES
           + SESSION19_GUARDED_NOTES + SESSION20_GUARDED_NOTES + SESSION21_GUARDED_NOTES
           + SESSION22_GUARDED_NOTES + SESSION23_GUARDED_NOTES + GUARDED_SWITCH_NOTES),
    Report("mc_ortho_no_altimeter", "Orthographic patches without the altimeter (observability)",
           "mc_1km_500's set-up with the paper's orthographic camera: pixel positions depend only on the direction "
           "of r, so the altitude error is never corrected and grows through the orbit's dynamics. Since the truths "
           "of issue 16 (dispersed starts, GRGM900C, attitude and catalog errors) and mc_1km_500's int8 detector, "
           "the bare quadrant spread gets few fixes a frame here and most trials lose lock (rows below, and "
           "errors.png); before them (one truth, no attitude or catalog errors, published until 2026-12-17): final "
           "horizontal error 6.3 m, altitude 731 m, 0.17 converged. Until 2026-12-18 (git d5709bd) 38 of the 100 "
           "trials stopped at frame 0 on a round-off asymmetry of the filter's prior (experiments/mc_1km_500 has "
           "it); they now fly on: lock lost 0.94 -> 0.92, and the means are over all 100 trials (final 3D error "
           "1,771 m over the 62 flying then, 2,577 m over all now)." + ORTHO_SWITCH_NOTES,
           "python -m trn.run +experiment=mc_ortho_no_altimeter",
           [Row("initial 3D position error (m, mean)", "initial_pos_mean_m"),
            Row("final horizontal error (m, mean)", "final_horiz_mean_m"),
            Row("final altitude error (m, mean abs)", "final_alt_mean_m"),
            Row("final 3D position error (m, mean)", "final_pos_mean_m")],
           ["errors.png"]),
    Report("eval_detector", "The crater detector on held-out terrain",
           "Sec. II-B/C: the shipped detector and the OpenCV Hough baseline on 300 patches of the 150-180 E band "
           "never used in training, matched within 2 px. Since 2026-12-24 the default world (world=moonlike: the "
           "highlands saturated to Trask's equilibrium from 1 km) as a camera sees it (map=world_sensed: sun 120 deg "
           "azimuth, 15 deg elevation, the sensor model) and the detector for both Moons (detector=cnn_moon, "
           "models/unetpp_moon_cpu, each image's maps averaged with its half-turned copy's), beside the "
           "synthetic-Moon detector that was the default until then (detector=cnn, models/unetpp_cpu). Scored: "
           "craters >= 10 px whose rim is wholly in the frame (the challenge's 'fully observable' rule, which the "
           "paper supervises with) and that keep >= 20 % of a fresh crater's rim-to-floor relief in the DEM (the "
           "labels' rule); the 'every catalog crater' rows count them whatever their relief (issue 15's target: "
           "those whose whole rim is in the frame). The catalog lists the craters that keep at least half their "
           "rim (world.listing, experiments/world/README.md); the 'every drawn crater' rows score against all the "
           "world drew. A detection of any catalog crater is a match.",
           "python -m trn.run +experiment=eval_detector",
           [Row("recall (scored craters)", "cnn_moon_recall", ">= 0.90 (target)", "{:.3f}"),
            Row("precision", "cnn_moon_precision", ">= 0.90 (target)", "{:.3f}"),
            Row("precision against the false alarms >= 10 px only", "cnn_moon_precision_sized", "", "{:.3f}"),
            Row("center error, mean radial (px)", "cnn_moon_radial_mean_px", "0.8163", "{:.3f}"),
            Row("center error, std of radial (px)", "cnn_moon_radial_std_px", "0.4285 (target <= 0.43)", "{:.3f}"),
            Row("scored craters", "cnn_moon_truth", "", "{:,.0f}"),
            Row("recall, every catalog crater >= 10 px, whole rim in the frame", "cnn_moon_catalog_in_frame_recall",
                ">= 0.80 (issue 15)", "{:.3f}"),
            Row("precision, the same", "cnn_moon_catalog_in_frame_precision", ">= 0.90 (issue 15)", "{:.3f}"),
            Row("recall, every drawn crater >= 10 px, whole rim in the frame (listed in the catalog or not)",
                "cnn_moon_drawn_in_frame_recall", "", "{:.3f}"),
            Row("precision, the same", "cnn_moon_drawn_in_frame_precision", "", "{:.3f}"),
            Row("recall, every catalog crater >= 10 px, in the frame or not", "cnn_moon_catalog_recall", "",
                "{:.3f}"),
            Row("precision, every catalog crater >= 10 px", "cnn_moon_catalog_precision", "", "{:.3f}"),
            Row("x bias of the matched centres (px; the sun at 120 deg azimuth, +x east)", "cnn_moon_dx_mean_px",
                "", "{:+.3f}"),
            Row("y bias of the matched centres (px; +y south)", "cnn_moon_dy_mean_px", "", "{:+.3f}"),
            Row("false alarms", "cnn_moon_false_alarms", "", "{:,.0f}"),
            Row("of them off-centre: on a catalog crater, centre off by > 2 px (fraction)",
                "cnn_moon_off_centre_fraction", "", "{:.3f}"),
            Row("images per second (this run, 2 cores)", "cnn_moon_images_per_s", "", "{:.1f}"),
            # where the misses of every catalog crater in the frame are (trn.eval.anatomy; misses.csv by size, relief)
            Row("every catalog crater in the frame: nested in a larger one (fraction; its centre inside a catalog "
                "crater >= 1.5x its radius)", "cnn_moon_anatomy_nested_fraction", "", "{:.3f}"),
            Row("  recall of the nested ones", "cnn_moon_anatomy_recall_nested", "", "{:.3f}"),
            Row("  recall of the rest", "cnn_moon_anatomy_recall_not_nested", "", "{:.3f}"),
            Row("of its misses: nested (fraction)", "cnn_moon_anatomy_misses_nested_fraction", "", "{:.3f}"),
            Row("of its misses: found off-centre (a detection no crater took within half its radius)",
                "cnn_moon_anatomy_misses_off_centre_fraction", "", "{:.3f}"),
            Row("of its misses: no such detection within half its radius", "cnn_moon_anatomy_misses_unseen_fraction",
                "", "{:.3f}"),
            *[r for t in ("0.40", "0.45", "0.50") for r in (  # the same run's detections with a peak >= t
                Row(f"at centre threshold {t}: recall, every catalog crater >= 10 px, whole rim in the frame",
                    f"cnn_moon_at{t}_catalog_in_frame_recall", ">= 0.80 (issue 15)", "{:.3f}"),
                Row(f"at centre threshold {t}: precision, the same", f"cnn_moon_at{t}_catalog_in_frame_precision",
                    ">= 0.90 (issue 15)", "{:.3f}"))],
            *detector_rows("cnn", "synthetic-Moon detector (the default until 2026-12-24)", sized=True),
            *detector_rows("cnn_moon_verified", "candidate: the default with its verifier (cnn_moon_verified)",
                           sized=True),
            Row("Hough baseline: recall", "hough_recall", "", "{:.3f}"),
            Row("Hough baseline: precision", "hough_precision", "", "{:.3f}")],
           ["recall.png", "overlay.png"], notes=EVAL_DETECTOR_NOTES),
    Report("fit_verifier", "A verifier for the detector's peaks (detector=cnn_moon_verified)",
           "Not in the paper: a small classifier (trn.detect.verify) that reads the network's maps around each heat "
           "peak of 0.12 and up -- its heat and radius, the rim probabilities along circles about it -- and says "
           "whether it is a catalog crater >= 10 px, a smaller one or none (a match within 2 px after the rim "
           "refinement, as the scorer's). Fitted on 400 places outside the held-out band, each under its own sun "
           "and sensor (map=world_sensed_random), with detector=cnn_moon's network; 80 of them held out. Its "
           "min_ratio (keep when p(crater >= 10 px) / p(none) >= it) is chosen elsewhere: experiments/eval_detector.",
           "python -m trn.run +experiment=fit_verifier    # writes models/unetpp_moon_cpu/verifier.pt",
           [Row("candidates: no crater", "candidates_false", "", "{:,.0f}"),
            Row("candidates: a crater < 10 px", "candidates_small", "", "{:,.0f}"),
            Row("candidates: a crater >= 10 px", "candidates_useful", "", "{:,.0f}"),
            Row("cross-entropy, fitted frames (last epoch)", "fit_loss", "", "{:.4f}"),
            Row("cross-entropy, held-out frames", "val_loss", "", "{:.4f}"),
            *[r for t in ("0.3", "0.5", "0.7", "1") for r in (
                Row(f"held out, min_ratio {t}: share of the no-crater candidates kept", f"at{t}_kept_false", "",
                    "{:.3f}"),
                Row(f"held out, min_ratio {t}: share of the >= 10 px crater candidates kept", f"at{t}_kept_useful",
                    "", "{:.3f}"),
                Row(f"held out, min_ratio {t}: share of the < 10 px crater candidates kept", f"at{t}_kept_small",
                    "", "{:.3f}"))]],
           ["loss.png"]),
    Report("fit_lean", "The detector's centre lean, measured and subtracted (detector.lean)",
           "Not in the paper: the default detector's matched centres lean with the light, by an amount that depends on "
           "the crater's size (the heat peaks of small craters and the rim circles of large ones lean apart) and "
           "turns with the sun's azimuth (experiments/eval_detector's notes). A camera knows its sun, so the lean is "
           "calibrated like a sensor bias: measured on 150 places outside the held-out band (train split, seed 13) "
           "as the default camera sees them (map=world_sensed, sun 15 deg up) under eight sun azimuths, fitted per "
           "detected-radius bin as x and y leans linear in (1, sin az, cos az) (trn.eval.lean), and saved as "
           "models/unetpp_moon_cpu/lean.json, which detector=cnn_moon names (detector.lean). The Monte Carlo "
           "subtracts it, at its map's sun, from the detections the filter is given (trn.sim.setup.lean_correction; "
           "after the detections' cache). The check below fits on half of the images and subtracts on the other.",
           "python -m trn.run +experiment=fit_lean    # writes models/unetpp_moon_cpu/lean.json",
           [Row("matched pairs (craters >= 8 px across, within 3 px)", "pairs", "", "{:,.0f}"),
            Row("sun azimuths", "suns", "", "{:.0f}"),
            Row("sun elevation (deg)", "sun_elevation_deg", "", "{:.0f}"),
            Row("largest x or y bias of a sun's matched centres in either half, before (px; the halves' check)",
                "abs_bias_px_before", "", "{:.3f}"),
            Row("the same after the lean measured on the other half is subtracted (px)", "abs_bias_px_after", "",
                "{:.3f}"),
            Row("x bias at the Monte Carlo's sun (120 deg azimuth), mean of the halves, before (px)",
                "sun120_dx_mean_px_before", "", "{:+.3f}"),
            Row("  after (px)", "sun120_dx_mean_px_after", "", "{:+.3f}"),
            Row("y bias there, before (px)", "sun120_dy_mean_px_before", "", "{:+.3f}"),
            Row("  after (px)", "sun120_dy_mean_px_after", "", "{:+.3f}"),
            Row("radial error of the matches within 2 px, mean before (px)", "radial_mean_px_before", "", "{:.3f}"),
            Row("  after (px)", "radial_mean_px_after", "", "{:.3f}"),
            Row("radial error, std before (px)", "radial_std_px_before", "", "{:.3f}"),
            Row("  after (px)", "radial_std_px_after", "", "{:.3f}"),
            Row("matches within 2 px, mean per half and sun, before", "matches_before", "", "{:.1f}"),
            Row("  after", "matches_after", "", "{:.1f}")],
           ["lean.png"], notes=FIT_LEAN_NOTES),
    Report("eval_real", "The crater detector on real LRO NAC images",
           "Not in the paper (it scores on its own synthetic images): the shipped detector on 8 real LRO NAC images "
           "near the Chang'e-4 site (../shared/data/real/nac_dev, CraterDANet labels, 8,412 craters; GPL-3.0, read in "
           "place, never copied and never trained on), at the images' own scale. Rule (DeepMoon / PyCDA): a label "
           "of radius r is found by a detection with centre within 0.5 r and radius within 50 %, one-to-one, largest "
           "labels first; labels and detections with 6 <= r <= 60 px scored. The Hough baseline (the README's "
           "settings) and the previous, synthetic-Moon-only detector (models/unetpp_cpu) run in the same job. "
           "These 8 images were also used for model selection (no gradient steps): the checkpoint, the pyramid, "
           "test-time augmentation, and the centre threshold and radius scale (`+experiment=calibrate_real`, "
           "experiments/calibrate_real: its held-out check, each half of the images scored at the point "
           "chosen on the other half, is the less optimistic number). The radius scale (x 1.4) turns the "
           "network's rim-crest radius into the labels' box convention. Other NAC observations of the region, "
           "kept apart, are the independent check.",
           "python -m trn.run +experiment=eval_real",
           [*REAL_SCORE_ROWS,
            Row("centre error of matches (px, mean)", "center_error_px_mean", "", "{:.2f}"),
            Row("radius error of matches (relative, mean abs)", "radius_error_rel_abs_mean", "", "{:.3f}"),
            Row("NASA challenge score (x 100)", "challenge_score", "", "{:.2f}"),
            Row("the pyramid before calibration (threshold 0.25, radius scale 1, no TTA): F1", "uncalibrated_f1",
                "", "{:.3f}"),
            Row("the pyramid before calibration: recall, r 6-10 px", "uncalibrated_recall_r6-10", "", "{:.3f}"),
            Row("the same network at one scale (no enlarged pass, no TTA, radius scale 1): F1", "single_scale_f1",
                "", "{:.3f}"),
            Row("the same network at one scale: recall, r 6-10 px", "single_scale_recall_r6-10", "", "{:.3f}"),
            Row("Hough baseline: F1", "hough_f1", "0.153 (../shared README)", "{:.3f}"),
            Row("previous detector: F1", "previous_f1", "0.079 (issue 15)", "{:.3f}"),
            Row("labels scored", "labels", "", "{:,.0f}")],
           ["by_size.png", "overlay_0.png", "overlay_1.png"],
           notes="Since 2026-12-21 the pyramid (and `single_scale`) move peaks of radius >= 10 px toward the circle "
           "of highest rim probability (`detector.extraction.rim_refine: circle`; why and how it was chosen: "
           "experiments/eval_detector_real/README.md). Here, with the rule's 0.5 r centre tolerance, it changes "
           "little: the run before it (`python -m trn.run +experiment=eval_real "
           "detector.detector.extraction.rim_refine_min_px=null`, published 2026-12-17) scored F1 0.633, recall "
           "0.557 / 0.733 / 0.681 by bin, centre error 2.19 px; the circle alone from 20 px (published first this "
           "session) 0.634."),
    Report("calibrate_real", "The real-image detector's centre threshold and radius scale",
           "Not in the paper: the centre threshold and radius scale of detector=cnn_real_pyramid, chosen on the "
           "labelled NAC set that eval_real scores (../shared/data/real/nac_dev; model selection, no gradient "
           "steps). The network runs once (two-level pyramid, test-time flips) at the lowest threshold; every "
           "grid point re-scores those detections (same rule as eval_real). The radius scale absorbs the labels' "
           "convention (boxes around the crater's outer rim) against the network's rim-crest radius. Held-out "
           "check: the images in two groups, each scored at the point best on the other.",
           "python -m trn.run +experiment=calibrate_real",
           [Row("best centre threshold", "best_center_threshold", "", "{:.2f}"),
            Row("best radius scale", "best_radius_scale", "", "{:.2f}"),
            Row("F1 at the best point (chosen on these images)", "best_f1", "", "{:.3f}"),
            Row("held-out check: F1 (each half scored at the other half's best point)", "cv_f1", ">= 0.60 (issue 15)",
                "{:.3f}"),
            Row("held-out check: precision", "cv_precision", "", "{:.3f}"),
            Row("held-out check: recall", "cv_recall", "", "{:.3f}"),
            Row("held-out check: recall, r 6-10 px", "cv_recall_r6-10", ">= 0.50", "{:.3f}"),
            Row("held-out check: recall, r 10-20 px", "cv_recall_r10-20", ">= 0.50", "{:.3f}"),
            Row("held-out check: recall, r 20-60 px", "cv_recall_r20-60", ">= 0.50", "{:.3f}")],
           ["calibration.png"]),
    Report("quantize", "The shipped detector's int8 network (mc_5km's detector.precision=int8)",
           "Not in the paper: post-training static int8 quantization of models/unetpp_cpu (PyTorch FX, x86 engine), "
           "calibrated on 64 training places, for the Monte Carlo's 25,000 frames. Both networks run on the first "
           "64 held-out test places (150-180 E) with the same extraction; catalog craters >= 10 px with the whole "
           "rim in the frame, nearest detection within 2 px (not eval_detector's one-to-one rule nor its relief "
           "filter: a side-by-side check, not the detector's headline score). Network rates on one core.",
           "python -m trn.run +experiment=quantize",
           [Row("float detections int8 keeps (nearest within 2 px)", "int8_kept_fraction", "", "{:.3f}"),
            Row("int8 detections / float detections", "int8_count_ratio", "", "{:.3f}"),
            Row("int8 - float centre shift of kept detections (std per axis, px)", "int8_centre_shift_std_px", "",
                "{:.3f}"),
            Row("recall of catalog craters: float", "fp32_recall", "", "{:.3f}"),
            Row("recall of catalog craters: int8", "int8_recall", "", "{:.3f}"),
            Row("centre error against the catalog (std per axis, px): float", "fp32_centre_error_std_px", "",
                "{:.3f}"),
            Row("centre error against the catalog (std per axis, px): int8", "int8_centre_error_std_px", "",
                "{:.3f}"),
            Row("network, one core: float (channels-last, frozen trace), img/s", "fp32_network_img_s", "", "{:.1f}"),
            Row("network, one core: int8, img/s", "int8_network_img_s", "", "{:.1f}"),
            Row("int8 speed-up", "int8_speedup", "", "{:.2f}x"),
            Row("catalog craters scored", "fp32_catalog_craters", "", "{:,.0f}")]),
    Report("eval_detector_real", "The real-image detector on the synthetic Moon's held-out band",
           "The real-image detector (models/unetpp_real_cpu, trained on domain-randomised scenes) scored exactly as "
           "eval_detector scores the synthetic-Moon detector: 300 patches of the held-out 150-180 E band, one-to-one "
           "within 2 px, craters >= 10 px. It was never trained on this world's look (sun fixed due east at 20 deg, "
           "no sensor model), so this is a domain shift for it, as real images are for the synthetic-Moon detector.",
           "python -m trn.run +experiment=eval_detector_real",
           [Row("recall (scored craters)", "cnn_real_pyramid_recall", "", "{:.3f}"),
            Row("precision", "cnn_real_pyramid_precision", ">= 0.90 (issue 15)", "{:.3f}"),
            Row("center error, mean radial (px)", "cnn_real_pyramid_radial_mean_px", "0.8163", "{:.3f}"),
            Row("center error, std of radial (px)", "cnn_real_pyramid_radial_std_px", "<= 0.40 (issue 15)", "{:.3f}"),
            Row("recall, every catalog crater >= 10 px, whole rim in the frame",
                "cnn_real_pyramid_catalog_in_frame_recall", ">= 0.80 (issue 15)", "{:.3f}"),
            Row("precision, the same", "cnn_real_pyramid_catalog_in_frame_precision", "", "{:.3f}"),
            Row("recall, every drawn crater >= 10 px, whole rim in the frame (listed in the catalog or not)",
                "cnn_real_pyramid_drawn_in_frame_recall", "", "{:.3f}"),
            Row("precision, the same", "cnn_real_pyramid_drawn_in_frame_precision", "", "{:.3f}"),
            Row("recall, every catalog crater >= 10 px, in the frame or not", "cnn_real_pyramid_catalog_recall", "",
                "{:.3f}"),
            Row("precision, every catalog crater >= 10 px", "cnn_real_pyramid_catalog_precision", "", "{:.3f}"),
            Row("false alarms", "cnn_real_pyramid_false_alarms", "", "{:,.0f}"),
            Row("of them off-centre: on a catalog crater, centre off by > 2 px (fraction)",
                "cnn_real_pyramid_off_centre_fraction", "", "{:.3f}"),
            Row("x bias of the matched centres (px; the sun is due east, +x)", "cnn_real_pyramid_dx_mean_px", "",
                "{:+.3f}"),
            Row("Hough baseline: recall", "hough_recall", "", "{:.3f}"),
            Row("Hough baseline: precision", "hough_precision", "", "{:.3f}")],
           ["recall.png", "overlay.png"], notes=EVAL_DETECTOR_REAL_NOTES),
    Report("eval_detector_sensed", "The detectors on the held-out band as a camera would see it",
           "Not in the paper (issue 15): eval_detector's 300 held-out patches and rule, the band rendered by "
           "map=world_sensed -- the world's DEM shaded for a sun at 120 deg azimuth and 15 deg elevation with soft, "
           "lit shadows (trn.data.dem_sun), then a sensor: blur, shot and read noise, offset, gamma, 8-bit "
           "quantisation (trn.world.sensor). Scored side by side on the same images: the real-image detector at "
           "one scale as mc_5km_sensed flies it (cnn_real), the same network as a two-level pyramid "
           "(cnn_real_nav), the synthetic-Moon detector (cnn, trained on the WAC-like mosaic with the sun due "
           "east) and the Hough baseline. None was trained on this rendering.",
           "python -m trn.run +experiment=eval_detector_sensed",
           [*detector_rows("cnn_real", "real-image detector, one scale", drawn=True),
            *detector_rows("cnn_real_nav", "real-image detector, pyramid"),
            *detector_rows("cnn", "synthetic-Moon detector"),
            Row("Hough baseline: recall", "hough_recall", "", "{:.3f}"),
            Row("Hough baseline: precision", "hough_precision", "", "{:.3f}"),
            Row("scored craters", "cnn_real_truth", "", "{:,.0f}")],
           ["recall.png", "overlay.png"], notes=EVAL_DETECTOR_SENSED_NOTES),
    Report("mc_5km_sensed", "The 5 km Monte Carlo on the sensed world with the real-image detector",
           "Not in the paper (issue 15): mc_5km's set-up, truths and filter, the patches rendered by "
           "map=world_sensed (eval_detector_sensed has the rendering and how the detectors score on it) and "
           "detected by the real-image detector at one scale (detector=cnn_real, models/unetpp_real_cpu: "
           "domain-randomised synthetic training only). Deviations from mc_5km, for time (this rendering and "
           "detector run at ~8 frames/s on 2 cores, the int8 synthetic-Moon detector on the mosaic at ~50): 20 "
           "truths, not 50 (trial i flies truth i mod 20); one fixed sun (120 deg azimuth, 15 deg elevation) for "
           "every frame; the detector's one-scale pass, not its calibrated pyramid. The filter's detector error "
           "model is measured on this detector's own detections, as mc_5km's is.",
           "python -m trn.run +experiment=mc_5km_sensed",
           MC_5KM_ROWS,
           MC_FIGURES,
           MC_5KM_SENSED_NOTES),
    Report("eval_real_moon", "The detector for both Moons on real LRO NAC images",
           "Not in the paper (issue 15): eval_real's images, rule, pyramid and test-time flips for "
           "models/unetpp_moon_cpu (the real-image network fine-tuned on the moonlike world's randomised patches "
           "beside its scenes), at the threshold and radius scale of `+experiment=calibrate_real "
           "detector=cnn_moon_pyramid` (chosen on these images, as eval_real's are). In the same run: the network it "
           "started from as eval_real runs it (scenes only), the Hough baseline and the synthetic-Moon detector.",
           "python -m trn.run +experiment=eval_real_moon",
           [*REAL_SCORE_ROWS,
            Row("centre error of matches (px, mean)", "center_error_px_mean", "", "{:.2f}"),
            Row("NASA challenge score (x 100)", "challenge_score", "", "{:.2f}"),
            Row("the network it started from (models/unetpp_real_cpu, as eval_real runs it): F1", "scenes_only_f1",
                "", "{:.3f}"),
            Row("the network it started from: recall, r 6-10 px", "scenes_only_recall_r6-10", "", "{:.3f}"),
            Row("Hough baseline: F1", "hough_f1", "0.153 (../shared README)", "{:.3f}"),
            Row("synthetic-Moon detector (models/unetpp_cpu): F1", "previous_f1", "0.079 (issue 15)", "{:.3f}"),
            Row("labels scored", "labels", "", "{:,.0f}")],
           ["by_size.png", "overlay_0.png", "overlay_1.png"], notes=EVAL_REAL_MOON_NOTES),
    Report("eval_detector_moon", "The detector for both Moons on the moonlike world's held-out band (session 27)",
           "Not in the paper (issue 15; since 2026-12-24 eval_detector itself runs this world and detector, "
           "without cnn_real): "
           "eval_detector's 300 held-out patches (150-180 E) and rule on world=moonlike "
           "(the highlands saturated to Trask's equilibrium from 1 km, a quarter of the roughness), rendered by "
           "map=world_sensed (sun 120 deg azimuth, 15 deg elevation; the sensor model). The detector for both "
           "Moons at one scale (detector=cnn_moon, models/unetpp_moon_cpu: fine-tuned on this world's train "
           "patches outside the band, each under a random sun and sensor, beside the domain-randomised scenes; "
           "each image's maps averaged with its half-turned copy's), "
           "the network it started from at its own threshold (cnn_real), the synthetic-Moon detector (cnn) and "
           "the Hough baseline, on the same images.",
           "python -m trn.run +experiment=eval_detector_moon",
           [*detector_rows("cnn_moon", "detector for both Moons, one scale", drawn=True, sized=True),
            *detector_rows("cnn_real", "the network it started from (cnn_real)", sized=True),
            *detector_rows("cnn", "synthetic-Moon detector", sized=True),
            Row("x bias of the matched centres, detector for both Moons (px; the sun at 120 deg azimuth, +x east)",
                "cnn_moon_dx_mean_px", "", "{:+.3f}"),
            Row("x bias of the matched centres, the network it started from (px)", "cnn_real_dx_mean_px", "",
                "{:+.3f}"),
            Row("Hough baseline: recall", "hough_recall", "", "{:.3f}"),
            Row("Hough baseline: precision", "hough_precision", "", "{:.3f}"),
            Row("scored craters", "cnn_moon_truth", "", "{:,.0f}")],
           ["recall.png", "overlay.png"], notes=EVAL_DETECTOR_MOON_NOTES),
    Report("mc_5km_moon", "The 5 km Monte Carlo on the moonlike world with the detector for both Moons (20 truths)",
           "Not in the paper (issue 15; since 2026-12-24 mc_5km itself flies this world and detector, on 50 truths): "
           "mc_5km_sensed (20 truths; one sun, 120 deg azimuth and 15 deg elevation; "
           "the sensor model) on world=moonlike with detector=cnn_moon (models/unetpp_moon_cpu at one scale, each "
           "frame averaged with its half-turned copy). The "
           "filter's detector error model is measured on this detector's own detections, as mc_5km's is.",
           "python -m trn.run +experiment=mc_5km_moon",
           MC_5KM_ROWS,
           MC_FIGURES,
           MC_5KM_MOON_NOTES),
    Report("characterize_6500", "Global sensor characterization (6,500 images)",
           "Sec. IV-C: the detector on 6,500 images uniform over the sphere, matched to the catalog within 2 px "
           "(craters >= 10 px scored). Its per-axis sigma (sigma.json here) is the navigation experiments' "
           "measurement noise (`measurement=cnn` reads it). Since 2026-12-24 on the default world as a camera sees "
           "it (world=moonlike, map=world_sensed) with the detector for both Moons (detector=cnn_moon).",
           "make characterize    # = python -m trn.run +experiment=characterize_6500",
           [Row("matches", "matches", "80,293", "{:,.0f}"),
            Row("mean radial error (px)", "radial_mean_px", "0.8163", "{:.4f}"),
            Row("std of the radial error (px)", "radial_std_px", "0.4285", "{:.4f}"),
            Row("x bias (px)", "dx_mean_px", "about 0", "{:+.4f}"),
            Row("y bias (px)", "dy_mean_px", "about 0", "{:+.4f}"),
            Row("per-axis sigma (px)", "sigma_px", "", "{:.4f}"),
            Row("recall (craters >= 10 px)", "recall", "", "{:.3f}"),
            Row("false-detection rate", "false_detection_rate", "", "{:.3f}"),
            Row("held-out terrain (images sharing no ground with the detector's training patches): images",
                "held_out_images", "", "{:,.0f}"),
            Row("held-out: per-axis sigma, 2 px gate (px)", "held_out_sigma_px", "", "{:.4f}"),
            Row("held-out: recall", "held_out_recall", "", "{:.3f}"),
            Row("wall time (s)", "seconds", "", "{:.0f}")],
           ["errors.png"], notes=CHARACTERIZE_NOTES),
    Report("fault_matrix", "Sensor faults in the navigation loop",
           "Robustness (not in the paper): mc_5km's set-up with the simulated detector and faults injected -- false "
           "alarms, misses, 20-frame blackouts, a 2 px bias, planted wrong matches. table.csv has every case.",
           "python -m trn.run +experiment=fault_matrix",
           [Row("fault-free final 3D error (m)", "baseline_final_pos_mean_m"),
            Row("50% false alarms (m)", "false_alarms_50_final_pos_mean_m"),
            Row("50% misses (m)", "misses_50_final_pos_mean_m"),
            Row("two 20-frame blackouts (m)", "blackout_20_frames_final_pos_mean_m"),
            Row("25% planted wrong matches (m)", "wrong_matches_25_final_pos_mean_m"),
            Row("2 px detector bias (m)", "bias_2px_final_pos_mean_m"),
            Row("bounded cases (of all)", "bounded_cases", fmt="{:.0f}")],
           ["errors.png"],
           "A constant bias common to all craters is indistinguishable from a position offset (2 px = 781 m): no "
           "gate can see it, so that case is expected to fail the 3x criterion; calibrate biases out. **The default "
           "switch (2026-12-24, session 28).** Rerun on the default world (the simulated detector projects its "
           "denser catalog: 25.6 fixes a frame fault-free, 12.9 before): fault-free 47.6 m, every case but the bias "
           "bounded as before. On world=synthetic (git 21facdf; `python -m trn.run +experiment=fault_matrix "
           "world=synthetic task.publish=false`): fault-free 56.3 m, the 2 px bias 819.7 m, the others 54.5-55.8 m."),
]  # fmt: skip


def latest_run(client, name: str):
    """The newest FINISHED run of experiment `name` that published to the repo (tag trn.published)."""
    exp = client.get_experiment_by_name(name)
    if exp is None:
        return None
    runs = client.search_runs([exp.experiment_id], "attributes.status = 'FINISHED' and tags.`trn.published` = '1'",
                              max_results=1, order_by=["attributes.start_time DESC"])  # fmt: skip
    return runs[0] if runs else None


def render(report: Report, run, folder: Path) -> str:
    lines = [f"# {report.title}", "", "_Written by `make report` from the MLflow store; do not edit by hand._", "",
             report.reproduces, "", "```bash", report.command, "```", ""]  # fmt: skip
    if run is None:
        lines += ["No published run of this experiment in the store yet: run the command above, then `make report`."]
        return "\n".join(lines) + "\n"
    m = run.data.metrics
    lines += [f"Latest run: `{run.info.run_id}` ({run.data.tags.get('trn.overrides', '') or 'no overrides'}).", "",
              "| quantity | trn | paper |", "|---|---|---|"]  # fmt: skip
    for row in report.rows:
        value = report_value(m, row)
        lines.append(f"| {row.label} | {value} | {row.paper} |")
    lines.append("")
    for fig in report.figures:
        if (folder / fig).exists():
            lines += [f"![{fig}]({fig})", ""]
    if report.notes:
        lines += [report.notes, ""]
    return "\n".join(lines)


def report_value(metrics: dict, row: Row) -> str:
    value = metrics.get(row.metric)
    return "n/a" if value is None or value != value else row.fmt.format(value)  # absent or NaN: n/a


def write_reports(client, experiments_dir: Path) -> list[Path]:
    written = []
    for report in REPORTS:
        folder = experiments_dir / report.name
        folder.mkdir(parents=True, exist_ok=True)
        path = folder / "README.md"
        run = latest_run(client, report.name)
        if run is None and path.is_file():  # this store has no published run: keep what another store wrote
            continue
        path.write_text(render(report, run, folder))
        written.append(path)
    return written


MARK_BEGIN = "<!-- trn-report: "
MARK_END = "<!-- /trn-report -->"


def fill_generated_sections(path: Path, client) -> bool:
    """Rewrite the generated sections of a hand-written document (a README, a model card): each
    `<!-- trn-report: NAME -->` ... `<!-- /trn-report -->` block becomes the table of report NAME from its
    latest published run. Returns whether the file changed."""
    text = path.read_text()
    by_name = {r.name: r for r in REPORTS}
    out, pos, changed = [], 0, False
    while (start := text.find(MARK_BEGIN, pos)) >= 0:
        head_end = text.index("-->", start) + 3
        name = text[start + len(MARK_BEGIN) : head_end - 3].strip()
        end = text.index(MARK_END, head_end)
        if name not in by_name:
            raise ValueError(f"{path}: generated section names an unknown report {name!r}; known: {sorted(by_name)}")
        report, run = by_name[name], latest_run(client, name)
        body = ["", "_Generated by `make report` from the MLflow store; do not edit by hand._", ""]
        if run is None and "From run `" in text[head_end:end]:  # this store has none: keep what another wrote
            out += [text[pos:end]]
            pos = end
            continue
        if run is None:
            body += [f"No published run of `{name}` yet: `{report.command.split('#')[0].strip()}`, then `make report`."]
        else:
            body += [f"From run `{run.info.run_id}` of `{name}`:", "", "| quantity | value | reference |",
                     "|---|---|---|"]  # fmt: skip
            body += [f"| {row.label} | {report_value(run.data.metrics, row)} | {row.paper} |" for row in report.rows]
        new = "\n".join(body) + "\n"
        changed |= text[head_end:end] != new
        out += [text[pos:head_end], new]
        pos = end
    out.append(text[pos:])
    if changed:
        path.write_text("".join(out))
    return changed

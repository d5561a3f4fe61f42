"""The prose of `make report`'s READMEs: what each experiment's runs found beyond its table -- the
history, the diagnoses, the variants tried and their commands. The tables themselves are the metrics of
the latest published run (trn/workflow/report.py); the numbers typed here each name the command that
measured them."""

#: The paper's configurations differ from trn's Monte Carlo in what the truth holds; listed beside results.
TRUTH_NOTES = (
    "Deviations from the paper, all of which make the numbers harder: each trial flies its own truth "
    "(its start spread uniformly over the held-out band, task.spread, then dispersed, task.dispersions), moved "
    "by the GRGM900C field to degree 20 while the filter carries that field to degree 2 (J2, C22; the paper's: "
    "a point mass) and estimates the rest as three Gauss-Markov acceleration states (a sigma per local axis -- "
    "up, along track, cross track -- and a correlation time, fitted to the field over 24 planned arcs drawn like "
    "the truths: filter.acceleration_sigma/time_s=auto; its evidence: experiments/mc_5km_white and "
    "experiments/mc_5km), with star-tracker noise and a camera misalignment "
    "(Blue Canyon NST data sheet; Speyerer et al. 2016), catalog errors (one 100 m WAC pixel) and a focal "
    "length / pixel-scale error (1e-4, an assumption). The paper's own runs had none of these."
)


#: How the filter models the detector's correlated errors (mc_5km, mc_1km_500_guarded), and the evidence.
ERROR_MODEL_NOTES = (
    " Error model (issue 17), every part measured along these truths' frames by trn.eval.correlation, not "
    "tuned on the result, on the fixes the matcher takes at the true state (craters the filter predicts, 8 px "
    "and up; since 2026-12-22: before, every true crater the detector found, most of them smaller -- below): "
    "each crater's own bias (at its first frame) and drift as it crosses the image "
    "(drift_fit: least-squares line per crater track, 2 px gate), a white rest inflated for its few frames of "
    "memory, and an offset common to every crater of a frame -- constant plus Gauss-Markov (common_mode_fit: "
    "the covariance between different craters' errors, so no crater's own bias enters it; the same sun moves "
    "every centre alike) -- and a drift every crater of a truth shares (drift_fit: the spread over truths of "
    "their craters' mean drift, less what the craters' own drifts put into a mean of that many; two constant "
    "states that move every crater's bias). The crater states live in x while the crater is in view (added on "
    "its first match, marginalised when it leaves); the camera misalignment's offset stays a consider term, and "
    "its turn about the boresight is a state (filter.rotation_state, since session 15; below). The correlated "
    "Cramer-Rao bound is that same model's covariance recursion along each truth (catalog and pointing errors "
    "and the turn included). Why the shared drift: without it (mc_5km's filter of 2026-12-16, `python -m trn.run "
    "+experiment=mc_5km filter.common_drift_sigma_pxps=null`, rerun 2026-12-17) the steady-state NEES of the "
    "position alone was 2.98 (3 expected) and of the velocity alone 3.94, NEES in band on 0.10 of frames: the "
    "overconfidence was all in the velocity, and a drift every crater shares is, to crater fixes, a velocity "
    "(0.0006 px/s is 0.23 m/s at 390 m/px). The NIS below 1 is the white rest's inflation for its few frames of "
    "memory (R is the variance a short-memory error carries into a fix, more than one frame's). Measured but "
    "not modelled: the camera model's scale error (task.intrinsics_error, 1e-4; with the pinhole camera about "
    "10 m of altitude at 100 km)."
)


#: mc_5km's previous filter, beside the one it has now (numbers published at git 2f735a9).
MC_5KM_PREDECESSOR = (
    " "
    "Its predecessor, R inflated for an AR(1) correlation (mc_5km until 2026-12-16, published at git 2f735a9: "
    "`python -m trn.run +experiment=mc_5km filter.error_correlation_time_s=auto filter.crater_bias_sigma_px=null "
    "filter.common_offset_sigma_px=null filter.common_bias_sigma_px=null`), gave NEES in band on 0.58 of "
    "frames and a mean near 6 only by being under-confident where few craters are in view and over-confident "
    "elsewhere, with a NIS of 0.02 per degree of freedom and an RMS error 2.07x its own AR(1) bound (final "
    "velocity error 0.118 m/s there): a better-looking band fraction from a wrong model."
)


#: mc_1km_500_guarded's previous filter (the paper's R: r_scale 2), beside the one it has now (git 2f735a9).
MC_1KM_GUARDED_PREDECESSOR = (
    " Its predecessor, the paper's R (the characterised sigma x r_scale 2, adaptive): steady-state error 113.9 m, "
    "velocity 0.421 m/s, 0.98 converged, NEES in band on 0.148 of frames, inside 3 sigma 0.99996 "
    "(`python -m trn.run +experiment=mc_1km_500_guarded filter.r_scale=2 filter.crater_bias_sigma_px=null "
    "filter.common_offset_sigma_px=null filter.common_bias_sigma_px=null`): the error model gains accuracy and "
    "loses the band, as in mc_5km. The drift every crater shares (added 2026-12-17; without it, "
    "`filter.common_drift_sigma_pxps=null`, the error model of 2026-12-16 gave a steady-state NEES of 9.03) "
    "brings the NEES down but not into its band here: the position, the velocity and the radial position "
    "(no altimeter on this descent) are each above their expected value in the rows above, and the band of a "
    "mean over trials 10 of which share each truth is narrower than their independence warrants -- but one "
    "trial per truth (50, the row above) is not in band either."
    " **The rim's image centre** (found 2026-12-17): under the pinhole camera the centre of a crater rim's image "
    "is not the projection of the crater's centre -- the Moon curves away, tilting each rim's plane, and the rim "
    "lies its sagitta below the centre -- an inward shift of about -1.3e-4 x (a / 10 px)^2 of its distance from "
    "the image centre, the same way for every crater (measured along these truths' frames against the centres' "
    "projections: -1.6e-4 for craters of 6-10 px radius, -2.4e-4 for 10-20 px, -5.5e-4 above: the detector "
    "reports the rim's centre, as it should). The filter read that scale as altitude: with the int8 detector "
    "at git d092b0e the steady-state altitude error averaged +17.9 m over the truths (+29.3 m with the float one), "
    "radial NEES 1.25, NEES 7.58, in band on 0.036 of frames. The camera model now predicts the centre of the "
    "rim's image (`trn.geo.cameras.PinholeCamera.rim_centre_points`: the pole of the line at infinity of the "
    "rim's image conic), for the filter's h(x) and for the truth its error model is fitted against: +1.3 m, "
    "radial NEES 1.04 and the position's 3.12 (3 expected). **Then the wrong matches**: with the consensus "
    "check at 2.5 px (`matcher.consensus_px=2.5`), 1.8 % of the fixes used were wrong, and the trial-frames "
    "with no wrong match in their last 60 frames (0.47 of the steady state) had a NEES of 6.31 where the others "
    "had 7.80 (the velocity's excess was theirs); NEES 7.10, in band on 0.172 of frames, 0.586 with one trial "
    "per truth. At "
    "1.5 px (3 sigma of a right pair's deviation from the median; conf/experiment/mc_1km_500_guarded.yaml) "
    "0.5 % are wrong: the rows above. A tighter filter gate instead (`filter.gate_probability=0.999`, consensus "
    "2.5 px) left 1.4 % wrong, NEES 6.97, 0.656 in band with one trial per truth."
)


#: Why Gauss-Markov states (mc_5km_white).
WHITE_Q_NOTES = (
    "Why Gauss-Markov states, not a white Q: what the filter's gravity leaves out of the degree-20 field is "
    "nearly constant over one 500 s pass (`python -m trn.nav.gravity +experiment=mc_5km` prints it and the fit). "
    "A white acceleration density cannot describe a slowly varying bias: the sweep in the experiment config's "
    "header (white Q alone, sigma_acc 1e-5, 1e-3, 1e-2; compare with `make compare`) leaves NEES outside its band "
    "on most frames, too high for small Q and too low for large. The states' sigma and correlation time are "
    "fitted to the field over 24 planned arcs drawn like the truths (known before flight; the truths themselves "
    "are not looked at), not tuned on the result."
)


#: Issue 17's along-track finding and its fix (2026-12-18), under mc_5km_white (and, shorter, the CNN runs).
FIELD_REALIZATION_NOTES = (
    " **Each truth its own pull (2026-12-18, session 14).** Until then the truths' starts were dispersed 2 deg "
    "(~60 km) about one nominal pass, and every trial flew the same unmodelled pull -- a near-constant vector over "
    "one 500 s pass (along track: mean -2.05e-4 m/s^2 where the Gauss-Markov sigma was 1.41e-4) -- so the "
    "trials averaged over one realization of the field and the ensemble's NEES read that shared bias as "
    "overconfidence: in band 0.680, velocity NEES along track 1.76, mean velocity error along track +0.032 m/s, "
    "12 standard errors over truths from zero (published at git 54b194f). Now each truth's start is spread "
    "uniformly over the held-out band (task.spread: phases 25 S-25 N, nodes 155-170 E, before the dispersions; "
    "trn.sim.truths.Spread), so each draws its own pull, and the Gauss-Markov fit is over 24 planned arcs drawn "
    "the same way on their own random stream. The spread alone did not do it: with the point-mass filter "
    "(`python -m trn.run +experiment=mc_5km_white filter.gravity_degree=0 task.publish=false`) NEES was in band "
    "on 0.798 of frames and the along-track velocity still biased (+0.039 m/s, 8.7 standard errors), because "
    "what a point mass leaves out is, pass after pass, pulled the same way along track by the zonal J2 over the "
    "same latitudes -- no zero-mean prior describes it (tests/test_filter_models.py checks this over the "
    "spread: beyond degree 2 the pull takes either sign from pass to pass). So the filter now carries the field "
    "to degree 2 (filter.gravity_degree: 2; the paper's filter: a point mass): the rows above. Higher degrees "
    "tried (`filter.gravity_degree=8` / `12`): what is left varies faster than a first-order Gauss-Markov "
    "process describes (fitted tau 166 / 128 s), NEES 7.56 / 7.10, in band on 0.790 / 0.784 of frames: not kept. "
    "**The bound.** The white-error bound assumes an estimator that knows the truth's whole field; the filter "
    "knows it to degree 2, and its RMS error sits about 1.6x that bound -- issue 17's 1.25x is not met by trn's "
    "filter. The bound of an estimator that knows the field to degree 2 and has the rest as the filter's own "
    "Gauss-Markov prior over the truths (the second bound row) is what it can approach: about 1.15x. Since "
    "session 15 that prior's sigma is per local axis (up, along, cross track; experiments/mc_5km has why): NEES "
    "in band 0.924 with the isotropic sigma (git 5e51af3), the rows above with it. The check with "
    "the filter knowing the whole field, the measurement side alone, is experiments/mc_5km_white_known_field. "
    "Every bound row is now pooled over the truths (the root mean square of each truth's bound, as the trials' "
    "RMS pools them), not truth 0's alone."
)


#: What spreading the truths over the band did to the CNN runs (2026-12-18), under mc_5km and mc_1km_500_guarded.
SPREAD_NOTES = (
    " **Spread over the band (2026-12-18, session 14).** The truths' starts now span the held-out band "
    "(task.spread) so that each draws its own gravity pull, and the filter carries the field to degree 2 "
    "(experiments/mc_5km_white has why: its white check now holds its band). With the CNN detector that cost "
    "the NEES band, which had held on truths that all flew one pass (mc_5km: in band on 0.822 of frames at git "
    "54b194f). On mc_5km the filter is now overconfident through the first 300 s -- the mean NEES over the 50 "
    "trials is 7.5-8.2 there -- and in its band on 0.74 of the steady state's frames (the row above): in the "
    "velocity (NEES along track 1.50, cross track 1.32) and the cross-track position (1.50), and the "
    "along-track velocity error is biased, +0.083 m/s, 7 standard errors over truths from zero, where the white "
    "check on the same truths has none (-0.001 m/s): an error of the detector along these truths' frames that "
    "the error model's zero-mean states do not hold. With the point-mass filter on the same truths "
    "(`python -m trn.run +experiment=mc_5km filter.gravity_degree=0 task.publish=false`, 2026-12-18) the bias "
    "is gone (-0.002 m/s) and the band is 0.370; a wider shared-drift prior "
    "(`filter.common_drift_sigma_pxps=0.0008`) made it worse (0.268, bias +0.092 m/s). **The loss is the degree-2 "
    "filter's, not the spread's**: on the old truths, every one on one pass, with the degree-2 filter "
    "(`python -m trn.run +experiment=mc_5km 'task.spread.arg_lat0_deg=[0,0]' 'task.spread.raan_deg=[0,0]' "
    "task.publish=false`, 2026-12-18) the band is 0.280 (0.97 over the steady state alone) and the along-track "
    "velocity bias +0.098 m/s -- where the point mass gave 0.822 on those truths. Not the degree-2 filter's "
    "wider Gauss-Markov sigma (2.6-3.2e-4 m/s^2 against the point mass's 1.4e-4 on one pass): held at 1.4e-4 "
    "(`python -m trn.run +experiment=mc_5km filter.acceleration_sigma=1.4e-4 task.publish=false`) it is worse "
    "(band 0.008, NEES 11.3, along-track velocity NEES 4.9, bias +0.110 m/s). The along-track velocity bias of "
    "~+0.1 m/s comes with the degree-2 field in CNN mode and not in the white check: an error of the detector "
    "along these frames that the point mass's unmodelled J2 pull happened to offset -- so I wrote then; session 15 "
    "found it is not the detector's (the next paragraph). "
    "On mc_1km_500_guarded (the same change, 2026-12-18): the "
    "steady-state NEES came closer to 6 (6.40, was 6.85) and the along-track velocity bias shrank (+0.054 m/s, "
    "2.5 standard errors; was +0.095, 4.5), but the band with one trial per truth fell (0.538, was 0.862): the "
    "cross-track position now runs over (NEES 1.43, was 1.05) and the radial under (0.77)."
)


#: Session 15's finding (2026-12-18): the CNN runs' along-track bias is the field's radial pull, not the detector.
RADIAL_PULL_NOTES = (
    " **The radial pull (2026-12-18, session 15): the sigma per local axis.** The +0.08 m/s along-track velocity "
    "bias above was not the detector's. The same filter, its error model held at the values fitted to the CNN's "
    "errors, on the simulated detector's white errors (`python -m trn.run +experiment=mc_5km "
    "measurement=simulated filter.crater_bias_sigma_px=0.296 filter.crater_drift_sigma_pxps=0.00425 "
    "filter.crater_white_sigma_px=0.4285 filter.common_offset_sigma_px=0.0219 filter.common_bias_sigma_px=0.0507 "
    "filter.common_bias_time_s=79.6 filter.common_drift_sigma_pxps=0.000428 task.publish=false`, at git 5e51af3, "
    "the isotropic sigma) was biased the same, +0.080 m/s at 9 standard errors: no detector in it. It is the "
    "field: over the planned arcs what degree 2 leaves out is mostly radial and of one sign over this band "
    "(`python -m trn.sim.planned_field +experiment=mc_5km`: mean up +2.7e-4 m/s^2, the arcs' means spread "
    "1.7e-4; rms up 3.6e-4, along track 1.8e-4, cross track 1.9e-4). With the altimeter holding the radius, v^2 "
    "/ r = g sets the speed, and a radial pull the filter does not know moves its along-track velocity by r g_up "
    "/ 2v = +0.15 m/s. The white check's fixes pin the along-track position frame after frame, so its velocity "
    "comes from the fixes and it showed no bias; the CNN runs' crater states (each crater's own bias and drift) "
    "leave the fixes little velocity information, so the velocity comes from the dynamics, and the isotropic "
    "Gauss-Markov sigma (2.6e-4 m/s^2, the rms over the three axes) underrated the radial pull. The sigma is now "
    "fitted per local axis (filter.acceleration_sigma=auto: [up, along, cross], the covariance following the "
    "estimate's axes): the rows above. The bias is still there (the states cannot tell a radial pull from an "
    "along-track velocity with the radius held), but the filter's covariance now holds it: mc_5km's NEES in band "
    "rose from 0.298 to 0.814 (`python -m trn.run +experiment=mc_5km filter.rotation_state=false "
    "task.publish=false`; with the turn below, 0.900: experiments/mc_5km), the white check's from 0.924 to "
    "1.000. Measured beside it, not adopted this session: R inflated for an AR(1) correlation instead of the "
    "crater states (the predecessor above) on these truths with the isotropic sigma: in band 0.914, bias +0.097 "
    "m/s, its wider R holding the same bias; the pointing offset estimated as states instead of a consider term "
    "(`filter.pointing_states=true`): 0.828; and, as a session patch only (not in the repo), the detector's "
    "common offset fitted per image axis -- it is anisotropic, 0.070 px with a 142 s correlation time along "
    "image x (the sun's axis) against 0.033 px and 32 s along y, where the pooled fit has 0.051 px and 80 s: "
    "0.820, cross-track velocity NEES 1.09 (1.39 pooled). **The turn about the boresight (session 15).** What "
    "was left across track was the camera misalignment's third axis. With the simulated detector's white errors "
    "on mc_5km's truths -- their attitude, catalog and intrinsics errors kept, which the white check drops -- "
    "the filter was overconfident across track (`python -m trn.run +experiment=mc_5km measurement=simulated "
    "task.publish=false` at git 62ebefa, before the state: NEES in band 0.150, steady-state NEES 8.15, "
    "cross-track velocity NEES 3.41); with no misalignment (`task.attitude_error.misalignment_arcsec=0`) 0.296 "
    "and 0.86 (under-confident: the crater states it then carries are for a catalog error alone); with the "
    "misalignment about the camera x and y axes but not about the boresight (a session patch) 0.966 and 0.83. A "
    "turn psi of the image (82.5 arcsec, 4e-4 rad, 1 sigma) moves each crater's error across track as it crosses "
    "the image, psi v / gsd = 1.7e-3 px/s every crater alike -- 0.65 m/s of cross-track velocity to a filter "
    "that does not know it -- and the consider term holds only the offset of the other two axes. The filter now "
    "estimates psi (filter.rotation_state: one constant state, prior sigma the misalignment's; a turn shows in "
    "the spread of a frame's craters, where an offset does not): the same command now is in band on 0.990 of "
    "frames, cross-track velocity NEES 0.87. The published rows are with both changes."
)


#: Session 15's two changes on the 1 km descent (mc_1km_500_guarded).
GUARDED_SESSION15_NOTES = (
    " On mc_1km_500_guarded (pinhole camera, no altimeter) both changes together, then 500 trials on 50 truths (ten"
    " trials each): NEES in band with one trial per truth 0.538 -> 0.778, over all 500 trials 0.270 -> 0.462, "
    "steady-state NEES 6.07, inside 3 sigma 0.9992, RMS 1.21x the correlated bound, lock lost 0.002 (published at "
    "git 495f6bd). **A truth per trial (2026-12-18, session 16; task.realizations: 500, the run issue 17 asks for: "
    "250,000 frames rendered and detected, 1 h 41 min on 2 cores, then 9 min of bounds and 8 of trials)** -- "
    "published at git d5709bd: NEES in its band on no frame. The band of a mean over 500 independent trials is "
    "narrow (5.70-6.31 for 6 states) and the steady-state NEES is 6.65, 11 % over: the filter is a little "
    "overconfident, and 50 truths could not show it (their band, 5.08-7.00, held 6.07). Most of the excess is "
    "across track (NEES of the cross-track position 1.19, velocity 1.29; the other axes 0.90-1.11), where the "
    "detector's common offset, pooled over the two image axes in the filter, is larger along image x (session 15's "
    "patch with an offset per image axis: cross-track velocity NEES 1.39 -> 1.09 on mc_5km) -- the next model "
    "change. 6.43 on trial-frames with no wrong match in the last 60 frames, 7.77 on the others. The trials share a"
    " radial velocity error of -0.056 m/s (9 standard errors over the truths; 50 truths had shown -0.033 +- 0.017) "
    "and +0.026 along track (3): with no altimeter the radius is held only by the craters' scale. Still met: inside"
    " 3 sigma 0.999, RMS 1.24x the correlated bound. Lock lost on 0.038 (19 of 500), where 50 truths had lost 1 of "
    "500 trials: the wider sample of truths finds more of the places where the guarded quadrant spread fails -- and"
    " 8 of the 19 were a round-off stop at frame 0 (below)."
)


#: Session 17's two changes (mc_5km and mc_1km_500_guarded): the common offset per image axis, the frame-0 stop.
SESSION17_NOTES = (
    " **The common offset per image axis (2026-12-18, session 17).** The detector's offset common to a frame's "
    "craters is anisotropic -- along image x (the sun's axis in the world) a Gauss-Markov part of 0.070 px with "
    "a 142 s correlation time on mc_5km's truths (0.073 px, 126 s on mc_1km_500_guarded's), along y 0.033 px and "
    "32 s (0.032, 36 s), where the pooled fit had 0.051 px and 80 s -- and the filter now takes a sigma and time "
    "per axis (filter.common_*: one number or [u, v]; auto: trn.eval.correlation.common_mode_fit per axis; the "
    "correlated bound the same). Against the pooled model on the same truths: mc_5km NEES in band 0.900 -> 0.898, "
    "steady-state NEES 5.85 -> 5.73, cross-track NEES (position / velocity) 1.57 / 1.12 -> 1.35 / 0.88, along "
    "track 0.84 / 1.00 -> 0.91 / 1.15; mc_1km_500_guarded steady-state NEES 6.65 -> 6.62, cross track 1.19 / "
    "1.29 -> 1.06 / 1.09, along track 1.03 / 1.11 -> 1.15 / 1.25. So the per-axis model moves the excess from "
    "across to along track and removes little of it: mc_1km_500_guarded's NEES stays out of its 500-trial band "
    "(5.70-6.31) on every frame. Kept because it is what the measurement shows, not for the score. **A trial "
    "stopped at frame 0 for round-off**: the local-axis acceleration prior T' diag T was symmetric only to the last "
    "bit, and a trial whose first frame matched nothing, with no altimeter (the 1 km descent's pinhole camera), "
    "kept it unsymmetrised until the health check's Cholesky test stopped it -- 8 of mc_1km_500_guarded's 500 "
    "trials (3 km from the truth at the start, no catalog crater matched in the first frame), which the lock-lost "
    "fraction counted; the prior is now symmetrised. Lock lost 0.038 -> 0.020 there (11 trials end above 200 m, "
    "most after many frames with a wrong match), final RMS over all trials 314 -> 97.6 m."
)


SESSION19_CATALOG_NOTES = (
    " **The catalog near the tracks (2026-12-21, session 19).** Each worker gets the catalog craters near the "
    "truths' tracks. Until this session they were found by sampling the tracks laid end to end at 200 points, "
    "which with many truths left whole truths unsampled: with mc_1km_500_guarded's 500 truths 5.1 % of a truth's "
    "nearby craters (a cone 1.6x the footprint) were missing from its catalog on average, 42 % at worst; on "
    "mc_5km's 50 truths, 10 truths had craters of >= 8 px in view missing (1.2 % of their craters in view on "
    "average, 11 % at worst) -- detected, never matched. Each track is now sampled on its own "
    "(trn.sim.setup.restrict_catalog), and each truth's catalog errors are drawn over its own craters, so truth j "
    "is the same world whatever task.realizations is (mc_1km_500's 50 truths are the first 50 of "
    "mc_1km_500_guarded's 500, catalog errors included). Experiments published before 2026-12-21 ran with the "
    "old catalog."
)


SESSION19_MC5KM_NOTES = (
    " mc_5km rerun with it (`python -m trn.run +experiment=mc_5km`, 2026-12-21; its truths' catalog errors are "
    "new draws as well, over each truth's own craters): NEES in band 0.898 -> 0.844, steady-state NEES 5.73 -> "
    "5.81, along-track position NEES 0.91 -> 1.22, cross track 1.35 -> 1.15, inside 3 sigma 1.000, RMS 1.14x "
    "the correlated bound (1.14)."
)


SESSION23_MC5KM_NOTES = (
    " **The error model on the fixes the filter is given (2026-12-22, session 23; experiments/mc_1km_500_guarded "
    "has why).** The fit now takes the pairs the matcher makes at the true state, of craters of 8 px and up "
    "(`measurement.fit_on=fixes`); here the linear assignment takes nearly every predicted crater, edge ones "
    "included, so the model grew (bias 0.296 -> 0.374 px, drift 0.0042 -> 0.0061 px/s, white 0.248 -> 0.336 "
    "px; 768,468 -> 313,465 matches fitted), and the bounds count only the craters of 8 px and up. Rerun "
    "(`python -m trn.run +experiment=mc_5km`): NEES in band 0.844 -> 0.926 of frames, but the steady state now "
    "runs under 6 (steady-state NEES 5.81 -> 5.34, in band on 0.73 of its frames, was 1.00): a little "
    "under-confident where it was a little over; inside 3 sigma 1.000; steady-state RMS 81.5 -> 84.3 m "
    "(the weights changed), the correlated bound 71.4 -> 76.1 m, RMS 1.14x -> 1.11x it."
)


SESSION19_BARE_NOTES = (
    " Rerun with it (2026-12-21; new catalog error draws as well): lock lost 0.318 -> 0.342, steady-state NEES "
    "81 -> 84, the converged runs' final mean error 118 m (118)."
)


SESSION19_GUARDED_NOTES = (
    " **The scale state on the descent (2026-12-21, session 19).** filter.scale_state is on here since this run "
    "(conf/experiment/mc_1km_500_guarded.yaml; session 18's simulated check above), which also has the catalog "
    "fix: 500 truths, rendered and detected in 1 h 20 min on 2 cores (52 frames/s; this machine's CPU has VNNI). "
    "NEES in band on no frame, as before. The steady-state NEES over all 500 trials is 13.7 (the row above), "
    "most of it one trial: trial 137 starts 3.6 km from its truth and from its fifth frame fixes on wrong craters, "
    "one or two a frame (a lone fix gives the consensus check nothing to compare), its 3-sigma shrinking from 6.5 "
    "to 0.65 km while its error grows to 8.8 km (steady NEES 3,614; one of the 3 lost, 0.006 against 0.020 "
    "published). Without that trial (the cache's trial parquet files) 6.52 against the "
    "published 6.62: radial position NEES 0.92 (0.95), along track position / velocity 1.19 / 1.22 (1.15 / "
    "1.25), cross track 1.14 / 1.14 (1.06 / 1.09), radial velocity 0.98 (0.92); the radial velocity bias the "
    "same (-0.053 m/s, 9 standard errors over the truths); steady-state mean error 83.5 m (86.4), its RMS 1.25x "
    "the correlated bound (1.24) -- with trial 137, 5.46x: issue 17's 2x is met without the lost trial, not with "
    "it. So in CNN "
    "mode the scale state moves the descent as little as it moved mc_5km: what is left is 15-20 % per "
    "horizontal axis, and the 500-trial band (5.70-6.31) is still missed. Beside it, the same truths with the "
    "scale state off (`python -m trn.run +experiment=mc_1km_500_guarded filter.scale_state=false "
    "task.publish=false`): lock lost 0.006 as well, trial 137 lost the same way -- the lock-loss change is the "
    "catalog fix's -- and without trial 137 a NEES of 6.72, radial position 1.00, along and cross track as "
    "above: the scale state takes 0.2 off the NEES, in the radial position."
)


SESSION20_GUARDED_NOTES = (
    " **Few fixes while the prediction is wide (2026-12-21, session 20).** Session 19's lost trial 137 (3.6 km "
    "from its truth at the start, a 2.6 px 1-sigma in the image) was fed one or two wrong fixes a frame from frame "
    "0: the consensus check runs on three or more, and the gate passes a wrong crater within the matcher's 3 px "
    "when the prediction itself is that uncertain. Now one or two fixes are used only while the prediction's own "
    "3-sigma in the image (H P H', no R) lies within the matcher's tau: `filter.few_fix_sigma_px: 1.0` "
    "(conf/experiment/mc_1km_500_guarded.yaml; null, off, elsewhere). Replayed on trial 137 alone (its truth's "
    "cached detections, the set-up of its first 138 truths): the session-19 code ended 9.4 km off with a "
    "steady-state NEES of 3,595; a limit of tau itself (1-sigma 3 px) refused only the late wrong fixes (NEES 426, "
    "still lost); at 1 px it took no wrong fix, used 1,882 right ones and ended 83 m off (NEES 6.93). The 1 px was "
    "chosen after the 3 px limit was seen to fail on that one trial: the rows above are the whole 500 with it. "
    "With it, the gate's bypass for the pairs' common residual (the regate) also needs three pairs now -- one or "
    "two carry no agreement to trust (trial 137 regated 5 frames, 2 after the change; it made no difference "
    "there). The 500 truths with both (`python -m trn.run +experiment=mc_1km_500_guarded`, the rows above): "
    "steady-state NEES over all 500 trials 13.74 -> 6.53 (trial 137 now converges), still out of its 500-trial "
    "band (5.70-6.31) on every frame; along-track position / velocity NEES 1.19 / 1.22, cross track 1.13 / 1.14, "
    "radial 0.91 / 0.98 -- the 15-20 % per horizontal axis of session 19 is untouched. Lock lost 0.006 -> 0.008: "
    "trials 5 and 135 now refuse the wrong lone fixes of their first frames and never find the right ones (final "
    "4.0 and 5.2 km, but honest: steady NEES 10.9 and 9.0), 315 and 342 end at 214 and 216 m (the 200 m limit). "
    "Those 4 trials keep the RMS at 3.9x the correlated bound (291.7 m against 74.0); without them 91.1 m, 1.23x, "
    "and NEES 6.45. Inside 3 sigma 0.9993. The clean-frame NEES (now only trial-frames that used a match) 6.29, "
    "after a wrong match 7.41. Measured beside it on the first 100 truths (`task.realizations=100 "
    "task.n_trials=100 task.publish=false`, session-19 code): CNN mode NEES 6.32, in its 100-trial band on 0.644 "
    "of frames, along-track velocity NEES 1.58, cross track 0.87; the simulated detector with the truth's "
    "attitude, catalog and camera errors kept (`measurement=simulated`) 6.24, 0.958, along-track velocity 1.19 -- "
    "the along-track velocity excess is there with no CNN. Tried and not kept: the drift every crater shares fitted "
    "per image axis (as the common offset is): 0.00051 px/s along image x (east, the sun's axis), 0.00010 along y, "
    "where the pooled fit gives 0.00037 to both -- on the same 100 truths NEES 6.32 -> 6.40, band 0.644 -> 0.624, "
    "no axis closer to 1."
)


EVAL_DETECTOR_REAL_NOTES = (
    "**Centres of the large craters from the rim map (2026-12-21, session 21).** Most of this detector's false "
    "alarms here were its own detections of catalog craters with the centre more than 2 px off (367 of 519 in the "
    "previous run), worst for the largest: the heat peak of a 50-100 px crater is drawn with sigma r/5 and sits "
    "~10 px from the centre along the sun's axis. Re-reading the peak (a wider centroid or a Gaussian fit over "
    "it; an ad hoc script, not in the repo) gained almost nothing (centres within 2 px 0.77 -> 0.78); the rim map "
    "does better. `conf/detector/cnn_real_pyramid.yaml` (and `cnn_real`) now move each peak of radius >= 10 px "
    "toward the circle along which the rim *probabilities* are highest (`trn.detect.peaks.circle_on_rim`: a grid "
    "search of centre and radius, no threshold -- the ellipse fit to rim pixels above 0.5, tried 2026-12-17, made "
    "this band worse, since a large crater's rim probabilities are mostly below 0.5), the circle's centre "
    "weighted r^2 / (r^2 + 12^2) against the peak's (`rim_blend_px: 12`). Chosen on 300 images of this world's "
    "**train** split (the real-image detector never trained on this world, so that split is unseen terrain for it "
    "too, not the scored band): `python -m trn.run +experiment=eval_detector_real task.split=train "
    "data.datasets.train.n=300 task.publish=false` with `detector.detector.extraction.rim_refine_min_px=null` "
    "(off), `=20 detector.detector.extraction.rim_blend_px=null` (the circle alone from 20 px), `=10 "
    "detector.detector.extraction.rim_blend_px=null` (alone from 10 px) and the default (from 10 px, blended): "
    "recall 0.856 / 0.869 / 0.866 / 0.871, precision 0.488 / 0.503 / 0.503 / 0.507, centre error mean 0.664 / "
    "0.596 / 0.540 / 0.488 px, std 0.451 / 0.416 / 0.410 / 0.386 px, x bias -0.03 / +0.03 / +0.26 / +0.19 px. "
    "The circles pull the 5-20 px craters' centres toward the sun (+x); the blend halves that and the spread "
    "falls most, so the default takes it and pays ~0.15-0.2 px of sunward bias (the x-bias row above: a bias "
    "the navigation filter's common-offset states can hold, a spread they cannot). On this band (the rows "
    "above) against the previous run: precision 0.793 -> 0.824, centre error mean 0.654 -> 0.496 px, std 0.435 "
    "-> 0.414 px, recall 0.875 -> 0.878 -- still short of issue 15's 0.90 and 0.40. (The circle alone from 20 px, "
    "published first this session and replaced: 0.820, 0.617, 0.417, bias -0.06.) What is left (a look at the "
    "20-px run's detections, not used to choose anything): the off-centre false alarms were then mostly 10-20 px "
    "craters (138 of 276, median 3 px off), where the heat peak is most of the centre. The train split scores a "
    "precision of only 0.50 (1,219 false alarms away from any catalog crater, against ~150 here): its "
    "low-contrast mare-like patches, stretched by the percentile normalisation, show the network soft "
    "depressions the catalog does not list."
)


EVAL_DETECTOR_SENSED_NOTES = ""


MC_5KM_SENSED_NOTES = ""


SESSION21_GUARDED_NOTES = (
    " **Which truth error holds the along-track velocity excess (2026-12-21, session 21; simulated detector, the "
    "first 100 truths, session-20 code).** `python -m trn.run +experiment=mc_1km_500_guarded measurement=simulated "
    "task.realizations=100 task.n_trials=100 task.publish=false`, then with `task.attitude_error=null`, "
    "`task.catalog_error=null`, `task.intrinsics_error=null`, and all three null: along-track velocity NEES 1.185 / "
    "1.175 / 1.125 / 1.174 / 1.042; steady-state NEES 6.24 / 6.19 / 6.34 / 6.23 / 5.91; in the 100-trial band on "
    "0.964 / 0.948 / 0.930 / 0.966 / 0.762 of frames (steady state 1.000 in all). No one error carries it: "
    "dropping any one leaves 1.13-1.18, dropping all three gives 1.04 (a per-axis mean over 100 trials moves "
    "~0.08 by chance, so this is a weak split). With the simulated detector this experiment is in its band; "
    "in CNN mode (the rows above) it is not -- the 15-20 % horizontal excess there comes with the CNN's errors."
    " **Reacquisition (same session).** Session 20's lost trials 5 and 135 started 3-4 km off, past the reach of the "
    "pre-shift in the first 10 frames, and never used a fix (the few-fix guard then refuses wrong lone ones). "
    "`filter.reacquire_frames: 10` (conf/experiment/mc_1km_500_guarded.yaml; null elsewhere): after 10 frames in "
    "a row with no fix used, the navigator hands the matcher k = 0 -- its acquisition mode, the pre-shift -- until "
    "one is used. Replayed alone (the set-up of the first 136 truths): trial 5 ends 102 m off (was 3,964), 135 "
    "38 m (was 5,177). The 500 truths with it (the rows above, `python -m trn.run +experiment=mc_1km_500_guarded`): "
    "RMS over the correlated bound **3.94 -> 1.24** (92.1 m against 74.0), lock lost 0.008 -> 0.004 (left: 315 and "
    "342 at 214 and 216 m, the 200 m limit), inside 3 sigma 0.9993, unfed fraction 0.004 -> 0.000; steady-state "
    "NEES 6.53 -> 6.52 and the band still 0.000 -- the horizontal excess (along 1.19 / 1.22, cross 1.13 / 1.14) "
    "is what keeps this experiment out of its band."
)


SESSION22_GUARDED_NOTES = (
    " **Adaptive R off (2026-12-22, session 22).** The navigator inflates R by max(1, NIS/m) on a frame whose "
    "innovations exceed their spread (`filter.adaptive_r`, on: R x 1.13 on average along these descents), which "
    "could hide an over-confident P behind a wider R. Off (`python -m trn.run +experiment=mc_1km_500_guarded "
    "filter.adaptive_r=false task.publish=false`, the 500 truths): steady-state NEES 6.52 -> 6.73, along-track "
    "position / velocity NEES 1.21 / 1.28, cross track 1.14 / 1.16, radial 1.02 / 1.07; clean-frame NEES 6.50, "
    "after a wrong match 7.63; inside 3 sigma 0.9991, RMS 1.26x the correlated bound, lock lost 0.004. The "
    "inflation takes 0.2 off the NEES where it is too high: kept. Per trial (the published run's trial files; "
    "an ad hoc script) the steady-state NEES has the median 5.68, 90th percentile 11.4 and 99th 17.5 -- a chi-square "
    "of 6 degrees scaled by ~1.06 (5.35, 10.64, 16.81): the steady state's errors hold for many frames, so each "
    "trial is about one draw, and the spread over trials is what a consistent filter gives. The 85 trials that "
    "never used a wrong match average 6.44; the correlation of a trial's NEES with its wrong matches is 0.10. So "
    "the excess is a uniform ~7 %, on the horizontal axes, over the whole descent (the mean falls from 7.5 in "
    "frames 0-49 to 6.5 in 450-499), not a few bad trials nor the wrong matches. In units of each axis's own "
    "sigma the steady-state errors share a mean of -0.24 across track (position), +0.21 along track (velocity) "
    "and -0.36 radially (velocity; 5-9 standard errors over trials), but those squared (0.06, 0.05, 0.13) are "
    "a small part of the per-axis NEES (1.13, 1.22, 0.98): what is too large is the spread, not a bias. A tighter "
    "per-crater gate, tried before with the looser 2.5 px consensus (the wrong matches, above), now with 1.5 px "
    "(`filter.gate_probability=0.999`, the rest as published; the 500 truths): right matches 0.997 -> 0.998, "
    "matches used per frame 3.77 -> 3.74, "
    "steady-state NEES 6.52 -> 6.52 (along 1.20 / 1.22, cross 1.14 / 1.13, radial 0.89 / 0.96), inside 3 sigma "
    "0.9993, RMS 1.25x the bound: nothing moves, as the split above says it would not."
)


SESSION23_GUARDED_NOTES = (
    " **The error model fitted on the fixes the filter is given (2026-12-22, session 23): NEES in its band.** "
    "The horizontal excess above was the fit's population, not the filter. The bias + drift + white and "
    "common-offset fits took every true crater within 5 px of a detection -- 150,000 tracks over the 500 truths, "
    "59 % of their rows craters under 8 px across, which the filter never predicts (filter.min_diameter_px) and "
    "whose errors are the smallest: per axis, within 2 px, 0.23-0.28 px under 8 px, 0.28-0.41 px from 8 to 20 "
    "px, 0.53-0.69 px from 20 px up, 0.60 px for craters cut by the frame's edge (an ad hoc script over the "
    "truths' cached detections). Fitted on the craters of 8 px and up alone (`measurement.fit_on=detections`) the "
    "model is larger than the published one (bias 0.384 px, drift 0.0061 px/s, white 0.333 px against 0.302, "
    "0.0042, 0.245) and the filter turns under-confident: on the first 100 truths (`python -m trn.run "
    "+experiment=mc_1km_500_guarded measurement.fit_on=detections task.realizations=100 task.n_trials=100 "
    "task.publish=false`) steady-state NEES 4.91, where the published run's first 100 trials had 6.40 -- the "
    "quadrant spread never takes most of those craters (edge, largest). So the fit now takes what the filter is "
    "given: the pairs the matcher makes at the true state, frame by frame (trn.eval.correlation.fix_tracks, "
    "`measurement.fit_on=fixes`, the default), of the craters it predicts; and the bounds count only the craters "
    "of 8 px and up (`measurement.min_diameter_px: ${filter.min_diameter_px}`). Chosen on the two 100-truth runs "
    "(both reported here), then run once on the 500. On those fixes the fit is bias 0.330 px, drift 0.0032 "
    "px/s, white 0.275 px, a common offset "
    "of [0.048, 0.037] px constant and [0.098, 0.075] px Gauss-Markov of [32, 8] s (the four fixes near the "
    "anchors share more than the whole frame does), AR(1) time 83 s (137 s before). The first 100 truths: "
    "steady-state NEES 5.98, in the 100-trial band on 0.99 of frames. The 500 (the rows above; `make "
    "mc-1km-guarded`): NEES in its 500-trial band on 0.882 of frames (0.000 before), steady-state NEES 6.52 -> "
    "6.09 (along track 1.06 / 1.11 position / velocity, cross track 1.04 / 1.05, radial 0.93 / 0.98), inside 3 "
    "sigma 0.9993 -> 0.9995; the errors are the same (steady-state RMS 92.1 -> 92.0 m, lock lost 0.004) -- the "
    "filter is now honest about them, no better. The correlated bound without the craters the filter cannot use "
    "rose 74.0 -> 77.8 m: RMS 1.24x -> 1.18x it. Issue 17's criteria for this experiment (NEES in band >= 0.70, "
    "inside 3 sigma >= 0.99, RMS <= 2x the correlated bound) now hold."
)


SESSION18_NOTES = (
    " **The camera's scale error (2026-12-18, session 18).** The along-track excess is not the CNN's. With the "
    "simulated detector's white 0.4285 px errors and nothing else (`python -m trn.run +experiment=mc_1km_500_guarded "
    "measurement=simulated task.attitude_error=null task.catalog_error=null task.intrinsics_error=null "
    "filter.crater_bias_sigma_px=null filter.crater_drift_sigma_pxps=null filter.crater_white_sigma_px=null "
    "filter.common_offset_sigma_px=null filter.common_bias_sigma_px=null filter.common_bias_time_s=null "
    "filter.common_drift_sigma_pxps=null task.publish=false`, 500 truths) the descent is consistent: NEES in band "
    "on 0.976 of frames, steady-state NEES 5.78, and the radial velocity bias of the CNN runs is there too (-0.051 "
    "m/s, 13 standard errors: the field's mean radial pull, which the filter's covariance holds). With the truth's "
    "attitude, catalog and camera errors kept (`... measurement=simulated task.realizations=250 task.n_trials=250 "
    "task.publish=false`) the trials with no wrong match had a NEES of 6.89, along track 1.19 (position) / 1.15 "
    "(velocity): the CNN runs' pattern, with no CNN. The camera model's scale error (task.intrinsics_error, 1e-4) "
    "was measured but not modelled; on the first 100 truths (`task.realizations=100 task.n_trials=100`) it is "
    "most of the excess: unmodelled, NEES in band 0.618 (steady state 0.280), steady-state NEES 6.74, radial "
    "position NEES 1.25 -- the altitude RMS 37.2 m against 33.7 m with no scale error (`task.intrinsics_error=null`"
    ": 0.920, 6.36, 1.03). The filter can now carry it as a state (filter.scale_state: one constant state, prior "
    "the truth model's sigma; the correlated bound has it always, as the truth does): 0.942 (steady state 1.000), "
    "6.38, radial 1.14 -- its 3-sigma altitude 99.6 -> 104.3 m, the error the same 37.2 m: with no altimeter the "
    "scale is not told apart from the altitude, so the state makes the filter honest, not better. On mc_5km's "
    "truths (orthographic, the altimeter; `python -m trn.run +experiment=mc_5km measurement=simulated "
    "task.publish=false`, then `filter.scale_state=true`): along-track velocity NEES 1.42 -> 1.20, steady-state "
    "NEES 5.66 -> 5.43, NEES in band 0.990 -> 0.924. Not turned on in the published experiments yet: "
    "mc_1km_500_guarded's 250,000 frames take ~5.5 h to render and detect on session 18's machine (12.6 "
    "frames/s, the network 80 % of it; its CPU has AVX-512 but no VNNI, and the int8 network ran 5.7 images/s on "
    "one thread there against the float one's 7.0), so its 500-truth "
    "run with `filter.scale_state=true` is left to the next session with the time or the cache. With the CNN on "
    "mc_5km's truths (`python -m trn.run +experiment=mc_5km filter.scale_state=true task.publish=false`) it moves "
    "nothing: NEES in band 0.896, steady-state NEES 5.73, along-track velocity NEES 1.21, cross-track position "
    "1.28, inside 3 sigma 1.000 (the published run's 0.898, 5.73, 1.15, 1.35, 0.9998)."
)

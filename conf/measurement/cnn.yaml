# The trained detector (config group `detector`, default: the shipped checkpoint) on the rendered truth
# frames: rendered and detected per truth (trial i flies truth i mod task.realizations), cached per truth.
_target_: trn.sim.sources.CnnSource
# The detector's per-axis sigma as measured by `make characterize` (its sigma.json); the paper's 0.4285
# until that has been run. Sets R (times filter.r_scale) and the Cramer-Rao bound.
sigma_px: ${trn.calibrated:${paths.root_dir}/experiments/characterize_6500/sigma.json,sigma_px,0.4285}
truth_tol_px: 2.0         # a detection within this of a true crater counts as that crater (bookkeeping)
# The craters the filter predicts (filter.min_diameter_px): the bound and the fit of the detector's errors (the
# filter's `auto` noise) count no smaller. Until 2026-12-22 the fit took every true crater the detector found,
# 59 % of them under 8 px, with errors of 0.23-0.28 px per axis against 0.28-0.69 px from 8 px up.
min_diameter_px: ${filter.min_diameter_px}
fit_gate_px: 2.0          # the error fit takes the matches within this of the truth (wider ones are the matcher's)
# Whose errors the fit describes: `fixes`, the pairs the matcher takes at the true state (the measurements the
# filter is given: the quadrant spread's four near its anchors, away from the edges), or `detections`, every
# detected crater >= min_diameter_px (mc_1km_500_guarded, first 100 truths: steady NEES 4.9 against 6.0 --
# craters the quadrant spread never takes, e.g. those cut by the frame's edge at 0.60 px, set the noise too high).
fit_on: fixes

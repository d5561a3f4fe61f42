# The trained detector (config group `detector`, default: the shipped checkpoint) on the rendered truth
# frames: rendered and detected per truth (trial i flies truth i mod task.realizations), cached per truth.
_target_: trn.sim.sources.CnnSource
# The detector's per-axis sigma as measured by `make characterize` (its sigma.json); the paper's 0.4285
# until that has been run. Sets R (times filter.r_scale) and the Cramer-Rao bound.
sigma_px: ${trn.calibrated:${paths.root_dir}/experiments/characterize_6500/sigma.json,sigma_px,0.4285}
truth_tol_px: 2.0         # a detection within this of a true crater counts as that crater (bookkeeping)
min_diameter_px: 10.0

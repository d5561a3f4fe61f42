# The trained detector (config group `detector`, default: the shipped checkpoint) on the rendered truth
# frames: rendered and detected once, cached; every trial reuses the detections.
_target_: trn.sim.sources.CnnSource
sigma_px: 0.4285          # the detector's characterised sigma (for R and the Cramer-Rao bound)
truth_tol_px: 2.0         # a detection within this of a true crater counts as that crater (bookkeeping)
min_diameter_px: 10.0

# The navigation Monte Carlo: `filter`, `matcher` and `measurement` on the `trajectory` truth.
_target_: trn.tasks.monte_carlo.run
_partial_: true
n_trials: 50
n_jobs: -1                # worker processes (-1: all cores)
seed: 0                   # trial i draws from the generator seeded [seed, i]
frames: null              # use only the first N frames of the trajectory (smoke runs)
initial_error:
  mode: fixed             # fixed: position_km in a random direction | gaussian: position_km sigma per axis
  position_km: 5.0
  velocity_sigma_mps: 10.0
altimeter_sigma_m: 1.0    # null: no altimeter
steady_fraction: 0.2      # "steady state" = the last 20% of the frames
converged_m: 500.0        # a run has converged if its final 3D error is below this
publish_dir: null         # also write figures + summary here (the experiment folder in the repo)
publish: null             # null: publish only the experiment's canonical run (trn/workflow/publish.py) | true | false
paper: {}                 # the paper's claims, printed beside trn's numbers
progress: true
error_correlation_time_s: null  # a number: also the bound for AR(1) pixel errors of this correlation time (s)
# -- the truths (trn.sim.truths): each realization its own trajectory, detections and errors ----------
realizations: null        # K truths, trial i flies truth i mod K; null: one per trial (independent trials)
spread:                   # where over the region the truths fly: uniform offsets [low, high] of the start (deg),
  # before the dispersions. What the filter's gravity leaves out of the truth's field is nearly constant over
  # one arc and changes from arc to arc; spread, each truth draws its own pull, as the filter's Gauss-Markov
  # prior (fitted over arcs drawn the same way) assumes -- dispersed a few km apart they would all share one
  # (trn.sim.truths.Spread). Nominal (165 E, from the equator north): starts 25 S to 25 N, nodes 155-170 E,
  # so every 100 km patch of a 500 s arc stays inside the held-out 150-180 E band. [0, 0] both: the shared pull.
  arg_lat0_deg: [-25.0, 25.0]
  raan_deg: [-10.0, 5.0]
dispersions:              # 1-sigma of the true initial state around data.datasets.trajectory
  arg_lat0_deg: 2.0       # along-track phase (about 60 km)
  raan_deg: 2.0           # start longitude (node)
  altitude_km: 1.0
  inclination_deg: 0.5
  velocity_mps: 0.5       # per axis, added to the start velocity
attitude_error:           # null: the attitude is known exactly
  # Star-tracker noise, white per frame, 1 sigma about the camera x, y and boresight: the Blue Canyon
  # Technologies NST data sheet (6 arcsec cross-axis, 40 arcsec about the boresight).
  noise_arcsec: [6.0, 6.0, 40.0]
  # Camera-to-tracker misalignment, fixed per realization, 1 sigma per axis: 20 m on the ground from 50 km
  # (4.0e-4 rad), the geodetic accuracy of calibrated LROC NAC pointing (Speyerer et al. 2016, Space Sci.
  # Rev. 200:357-392) -- an upper bound, as it also holds LRO's ephemeris error.
  misalignment_arcsec: 82.5
catalog_error:            # null: the filter's catalog is the world's truth
  # Per horizontal axis and in diameter, 1 sigma: one pixel of the 100 m/px LROC WAC mosaic that Robbins
  # (2018) traced the catalog on, its resolution floor. A catalog with its own per-crater uncertainty columns
  # (position_sd_m, diameter_sd_m) uses those instead.
  position_sigma_m: 100.0
  diameter_sigma_m: 100.0
intrinsics_error:         # null: the filter's camera model is exact
  # Relative error of the focal length (pinhole) or pixel scale (orthographic): an assumption of the order
  # of an on-orbit geometric calibration (not from a data sheet; replace with your camera's).
  scale_sigma: 1.0e-4

# The navigation EKF (state [v, r] in the Moon-fixed frame). Built by the Monte Carlo task, which adds
# the camera, the catalog, the matcher, the time step and the altimeter.
_target_: trn.nav.navigator.CraterNavigator
_partial_: true
sigma_px: ${measurement.sigma_px}  # per-axis pixel sigma of R ...
r_scale: 1.0                       # ... times this (the paper's mc_1km_500: 2, the 2-sigma bound)
sigma_acc: 1.0e-5                  # white acceleration noise in Q, m/s^2/sqrt(Hz) (beside the states below)
# The filter's own gravity: GRGM900C to this degree and order (2: the oblateness, J2 and C22, that every lunar
# navigation filter carries: zonal, it pulls every pass over the same latitudes alike, so no zero-mean prior
# describes it -- experiments/mc_5km_white/README.md). null / 0: the point mass (the paper's).
gravity_degree: 2
gravity_file: ${data.datasets.trajectory.gravity_file}
# What the filter's gravity leaves out of the truth's (GRGM900C to degree 20: ~2.5e-4 m/s^2 on a 100 km orbit beyond
# degree 2, nearly constant over one 500 s pass, different from pass to pass) as three first-order Gauss-Markov
# acceleration states, x = [v, r, a_u] (dynamic model compensation): steady-state sigma (m/s^2) and correlation
# time (s). acceleration_sigma: one number (the same along every Moon-fixed axis), or three, [up, along track, cross
# track], along the local axes of the current estimate -- what a field leaves out at orbit height is mostly
# radial, and an underrated radial pull biases the along-track velocity (the altimeter holds the radius, so
# v^2 / r = g sets the speed: dv = r dg / 2v; experiments/mc_5km/README.md). auto: fitted to that difference along
# the planned arcs (the nominal trajectory and arcs drawn like the truths, task.spread: trn.sim.setup.acceleration_model),
# per local axis; none when the truth is the point mass. null: no states, the white sigma_acc alone (which cannot
# describe a slowly varying acceleration: experiments/mc_5km/README.md has the measurements).
acceleration_sigma: auto
acceleration_time_s: auto
attitude: nadir                    # nadir (of the estimate; the orthographic patch) | known (star tracker)
jacobian: numerical                # numerical (the paper's central differences) | analytic
gate_probability: 0.9999           # per-crater image-plane gate (chi-square, 2 dof)
few_fix_sigma_px: null             # px: 1-2 fixes refused while the prediction's 1-sigma in the image exceeds this
reacquire_frames: null             # after this many frames in a row with no fix, the matcher's acquisition mode again
adaptive_r: true                   # scale R by max(1, NIS/m) when innovations exceed their spread
min_diameter_px: 8.0               # catalog craters smaller than this in the image are not predicted
frame_rotation: true               # Coriolis + centrifugal terms of the rotating frame (false: the paper's)
integrator: rk4                    # rk4 | kinematic (the paper's one-step update: a systematic 6.5e-4 m/s per step along track)
# Detector errors correlated from frame to frame (AR(1) of this correlation time, s): R x (1+rho)/(1-rho).
# auto: measured along the Monte Carlo truths' own frames (measurement=cnn; white for measurement=simulated).
error_correlation_time_s: null
# Per-crater error states (the other model of the same correlation; set one of the two): each matched crater's
# bias (px; prior sigma this, plus its catalog error) and drift (px/s) as states in x while it is in view, so R
# holds only the white rest. auto: the bias + drift + white fit of the detector's errors along the Monte Carlo
# truths' frames (trn.eval.correlation.drift_fit; no bias or drift for measurement=simulated: the catalog error
# alone). null: off (bias), no drift states (drift), sigma_px x r_scale (white).
crater_bias_sigma_px: null
crater_drift_sigma_pxps: null
crater_white_sigma_px: null
# The detector's error common to every crater of a frame (the same sun and terrain shift every centre alike), as
# image-plane states: a constant offset (sigma, px) and a Gauss-Markov part (sigma, px; correlation time, s).
# auto: fitted to the covariance between different craters' errors along the truths' frames
# (trn.eval.correlation.common_mode_fit). null: off.
common_offset_sigma_px: null
common_bias_sigma_px: null
common_bias_time_s: null
# A drift every crater's bias shares (px/s, per axis; two constant states): the detector's error changing alike
# as every crater crosses the image. auto: the spread over truths of their craters' mean drift
# (trn.eval.correlation.drift_fit). Needs the crater states. null: off.
common_drift_sigma_pxps: null
# State the common-mode offsets the filter cannot estimate (camera misalignment x altitude, the catalog's
# mean error over the craters in view) in the covariance it reports (a Schmidt consider term).
consider_biases: true
# Estimate that pointing offset instead (two image-plane states, constant, prior sigma from the truth model's
# misalignment); the consider term is then not added.
pointing_states: false
# Estimate the misalignment about the boresight (the image's turn about its centre: one constant state, prior sigma
# the truth model's misalignment; none without one). Off: not modelled -- it turns every crater's flow across
# track, psi v / gsd, which the consider term above does not hold (with the simulated detector on mc_5km's truths:
# cross-track velocity NEES 3.4 without it, 0.87 with it; experiments/mc_5km/README.md).
rotation_state: true
# Estimate the camera model's scale error (focal length, or an orthographic patch's pixel scale; one constant state,
# prior sigma the truth model's task.intrinsics_error; none without one). Off: not modelled -- it scales the craters'
# flow across the image by 1 + s, s v of ground speed every frame alike (1e-4: 0.16 m/s at 1.6 km/s).
scale_state: false

# @package _global_
# The paper's 500-run Monte Carlo as written (Sec. IV-D): 1 km sigma per axis, a 500 s descent, R from the
# characterised sigma (2-sigma bound) with adaptive scaling, the bare quadrant-spread association (no
# guards), no altimeter. The paper does not state the descent profile: trn coasts from the apolune of a
# 100 x 15 km descent orbit (the Apollo descent-orbit profile, about 60 x 8 nmi), 500 s at 1 s steps.
# Bearing-only navigation needs a perspective camera (an orthographic patch cannot see altitude; that case
# is `+experiment=mc_ortho_no_altimeter`), so this runs the pinhole camera with a star-tracker attitude.
# trn's guarded variant (pre-shift, walk, consensus): `+experiment=mc_1km_500_guarded`.
defaults:
  - override /task: monte_carlo
  - override /camera: pinhole
  - override /measurement: cnn
  - override /matcher: quadrant
  # the default world and detector (world=moonlike, detector=cnn_moon) since 2026-12-24; the synthetic Moon's:
  # world=synthetic detector=cnn_int8

name: mc_1km_500

data:
  datasets:
    trajectory:
      perilune_altitude_km: 15.0

task:
  n_trials: 500
  realizations: 50          # 500 trials on 50 truths (10 initial errors each): 25,000 frames to render + detect
  initial_error:
    mode: gaussian
    position_km: 1.0
    velocity_sigma_mps: 10.0
  altimeter_sigma_m: null
  converged_m: 200.0
  publish_dir: ${paths.root_dir}/experiments/mc_1km_500
  paper:
    steady_pos_mean_m: 50-100 m
    steady_vel_mean_mps: about 2.5 m/s

filter:
  r_scale: 2.0
  adaptive_r: true
  attitude: known
  jacobian: analytic  # checked against the numerical one by the tests; 25% faster here

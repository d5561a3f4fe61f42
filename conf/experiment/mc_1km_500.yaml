# @package _global_
# The paper's 500-run Monte Carlo (Sec. IV-D): 1 km sigma per axis, 500 s, R from the characterised sigma
# (2-sigma bound) with adaptive scaling, quadrant-spread association, no altimeter. Bearing-only
# navigation needs a perspective camera (an orthographic patch cannot see altitude; that case is
# `+experiment=mc_ortho_no_altimeter`), so this runs the pinhole camera with a known (star-tracker) attitude.
defaults:
  - override /task: monte_carlo
  - override /camera: pinhole
  - override /measurement: cnn
  - override /matcher: quadrant

name: mc_1km_500

task:
  n_trials: 500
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

matcher:  # the quadrant spread with its guards on. The paper's bare form -- matcher.relaxed_px=null
  #   matcher.consensus_px=null matcher.walk=false -- loses lock in about 15% of trials in the first frames.
  relaxed_px: 15.0
  relaxed_frames: 10
  consensus_px: 2.5
  walk: true

filter:
  r_scale: 2.0
  adaptive_r: true
  attitude: known
  jacobian: analytic  # checked against the numerical one by the tests; 25% faster here

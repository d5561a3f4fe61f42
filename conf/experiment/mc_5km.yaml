# @package _global_
# The paper's first navigation experiment (Sec. IV-A/B): 50 trials from a fixed 5 km initial error in a
# random direction (velocity 10 m/s per axis), orthographic 100 km patches along a 100 km orbit, the
# shipped CNN detector, linear assignment + consensus (relaxed, then tight), altimeter sigma 1 m.
# The default world and detector (since 2026-12-24): world=moonlike as a camera sees it (map=world_sensed)
# and the detector for both Moons (detector=cnn_moon, float: its int8 copy lost a tenth of the recall,
# experiments/mc_5km/README.md), ~16 frames/s render + detect on 2 cores.
#   python -m trn.run +experiment=mc_5km                      (make mc)
#   python -m trn.run +experiment=mc_5km measurement=simulated matcher=quadrant
#   python -m trn.run +experiment=mc_5km world=synthetic detector=cnn_int8    (the Moon and detector until 2026-12-24)
defaults:
  - override /task: monte_carlo
  - override /camera: ortho
  - override /measurement: cnn
  - override /matcher: hungarian

name: mc_5km

task:
  n_trials: 50
  initial_error:
    mode: fixed
    position_km: 5.0
    velocity_sigma_mps: 10.0
  altimeter_sigma_m: 1.0
  converged_m: 500.0
  publish_dir: ${paths.root_dir}/experiments/mc_5km
  paper:
    initial_pos_mean_m: 5000
    final_pos_mean_m: a few hundred m

filter:
  # The paper: "a fixed pixel-level covariance". trn: the detector's errors as measured along these very frames
  # (trn.eval.correlation): each crater's own bias and drift as states while it is in view, the offset common
  # to every crater of a frame (constant + Gauss-Markov) and a drift every crater shares as states, a white
  # rest in R (experiments/mc_5km/README.md has the evidence for each). R inflated for an AR(1)
  # correlation instead: filter.error_correlation_time_s=auto filter.crater_bias_sigma_px=null
  # filter.common_offset_sigma_px=null filter.common_bias_sigma_px=null.
  r_scale: 1.0
  crater_bias_sigma_px: auto
  crater_drift_sigma_pxps: auto
  crater_white_sigma_px: auto
  common_offset_sigma_px: auto
  common_bias_sigma_px: auto
  common_bias_time_s: auto
  common_drift_sigma_pxps: auto

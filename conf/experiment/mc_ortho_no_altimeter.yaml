# @package _global_
# The observability finding on record: mc_1km_500's set-up with the paper's orthographic patches and no
# altimeter. Orthographic pixels depend only on the direction of r, so altitude is never corrected:
# horizontal error converges, altitude error stays at its initial value.
defaults:
  - mc_1km_500
  - override /camera: ortho
  # on the default world and detector (world=moonlike, detector=cnn_moon) since session 30; until then
  # `world=synthetic detector=cnn_int8`

name: mc_ortho_no_altimeter

task:
  n_trials: 100
  converged_m: 200.0
  publish_dir: ${paths.root_dir}/experiments/mc_ortho_no_altimeter
  paper: null  # (not the parent experiment's claims)

filter:
  attitude: nadir

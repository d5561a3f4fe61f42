# @package _global_
# The filter's consistency check (issue 17): mc_5km's set-up and truths (the GRGM900C truth, the dispersed
# starts) with the simulated detector's independent white pixel errors of the characterised sigma and no
# attitude, catalog or intrinsics errors -- what the filter's models must get right before the CNN's
# correlated errors enter. Its filter: the point mass plus the Gauss-Markov acceleration states (auto).
#   python -m trn.run +experiment=mc_5km_white
#   python -m trn.run -m +experiment=mc_5km_white filter.acceleration_sigma=null filter.sigma_acc=1e-5,1e-3,1e-2
#     (white Q alone: the comparison in its README)
defaults:
  - mc_5km
  - override /measurement: simulated
  - _self_

name: mc_5km_white

task:
  attitude_error: null
  catalog_error: null
  intrinsics_error: null
  publish_dir: ${paths.root_dir}/experiments/mc_5km_white

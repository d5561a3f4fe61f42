# @package _global_
# The white check with the filter knowing the truth's field: issue 17's first check as it was first posed (truth
# and filter then shared the point mass) -- what the filter's measurement side must get right, the gravity taken
# out. mc_5km_white is the same check with trn's default filter, which knows the field to degree 2 and carries
# the rest as Gauss-Markov states.
#   python -m trn.run +experiment=mc_5km_white_known_field
defaults:
  - mc_5km_white
  - _self_

name: mc_5km_white_known_field

task:
  publish_dir: ${paths.root_dir}/experiments/mc_5km_white_known_field

filter:
  gravity_degree: ${data.datasets.trajectory.gravity_degree}  # the truth's own field
  acceleration_sigma: null  # nothing left to estimate: no Gauss-Markov states (the white sigma_acc stays)

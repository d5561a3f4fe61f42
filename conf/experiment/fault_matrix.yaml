# @package _global_
# Sensor faults in the navigation loop (simulated detector): mc_5km's set-up (50 trials) per case.
#   python -m trn.run +experiment=fault_matrix        -> experiments/fault_matrix/
defaults:
  - mc_5km
  - override /measurement: simulated
  - override /task: fault_matrix

name: fault_matrix

task:
  publish_dir: ${paths.root_dir}/experiments/fault_matrix
  paper: {}

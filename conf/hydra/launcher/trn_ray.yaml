# Ray (pip install -e '.[ray]'): jobs on a running Ray cluster (ray.init(address="auto")), or a local one.
defaults:
  - ray

ray:
  init:
    address: null  # "auto" to join a running cluster
  remote:
    num_cpus: 2
    num_gpus: 0

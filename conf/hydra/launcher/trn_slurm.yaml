# SLURM through submitit (pip install -e '.[slurm]'): one array job per sweep, e.g.
#   python -m trn.run -m +experiment=characterize_6500 characterize.shard='range(16)' characterize.num_shards=16 \
#       hydra/launcher=trn_slurm hydra.launcher.partition=gpu
# Each job logs to the tracking server in MLFLOW_TRACKING_URI (a shared store; see the README).
defaults:
  - submitit_slurm

timeout_min: 120
cpus_per_task: 4
gpus_per_node: 0
tasks_per_node: 1
mem_gb: 16
nodes: 1
partition: null
array_parallelism: 64
setup: []  # e.g. ["module load cuda", "source .venv/bin/activate"]

# Multi-GPU / multi-node through Lightning's DDP strategy (e.g. with hydra/launcher=submitit_slurm).
_target_: pytorch_lightning.Trainer
accelerator: gpu
devices: -1
num_nodes: 1
strategy: ddp
precision: 16-mixed
max_epochs: 180
log_every_n_steps: 50
num_sanity_val_steps: 0

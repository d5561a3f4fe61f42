_target_: pytorch_lightning.Trainer
accelerator: gpu
devices: 1
precision: 16-mixed
max_epochs: 180
log_every_n_steps: 50
num_sanity_val_steps: 0

_target_: pytorch_lightning.Trainer
accelerator: cpu
devices: 1
max_epochs: 30
max_time: "00:01:45:00"  # stop after 1 h 45 min on a laptop, keeping the best checkpoint
log_every_n_steps: 20
enable_progress_bar: true
num_sanity_val_steps: 0

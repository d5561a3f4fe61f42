# Train `model` with `trainer` on the `train` dataset of `data` (built first if absent).
_target_: trn.tasks.train_detector.run
_partial_: true
batch_size: 8
crop: null  # e.g. 128 for faster early epochs; full 256 images see whole large craters
val_fraction: 0.1
num_workers: 0
threads: null
init_from: null  # a detector checkpoint to fine-tune from (same encoder)
early_stopping_patience: null  # e.g. 15: stop when val_loss has not improved for this many epochs
resume_from: null  # a previous run's folder (or a .ckpt): continue from its last.ckpt (epoch, optimizer, schedule)
data_source: dataset  # dataset: the `train` dataset folder (masks head); scenes: a scene bank (centernet head);
# scenes+dataset: the scene bank and the `train` folder's patches, centernet targets from its catalog
dataset_patches: null  # with scenes+dataset: train on this many of the folder's patches (a seeded choice; null: all)
patch_min_relief: null  # with scenes+dataset: the patches' craters are targets from this relief (a fraction of a fresh
                        # crater's; the loss ignores them from half of it up); null: data.labels.min_relief (0.2)
scene_bank: {}  # with data_source=scenes: n, seed, size, workers, folder (null: cached by content)
select_on_images: null  # a folder of labelled images: checkpoint on their F1 (real_f1) instead of val_loss
select_every_n_epochs: 1
select_extraction: null  # extraction settings used for that scoring (e.g. {center_threshold: 0.3})
scene_render: null  # with data_source=scenes: elevation_deg [lo, hi], elevation_power, fill [lo, hi], fresh_probability,
                    # texture [lo, hi] (RMS slope), texture_hurst, psf_sigma_px [lo, hi]
scene_targets: null  # with data_source=scenes: the heatmap's widths, sigma = clip(sigma_frac r, min_sigma, max_sigma)
keep_epochs: false  # also keep every epoch's weights (checkpoints/epoch000.ckpt, ...)

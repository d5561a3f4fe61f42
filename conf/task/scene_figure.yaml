# Training scenes beside real labelled crops at matched crater sizes -> experiments/world/real_vs_synthetic.png
_target_: trn.tasks.scene_figure.run
_partial_: true
images: ${paths.root_dir}/../shared/data/real/nac_dev
scene_bank: {n: 3000, seed: 0, size: 256, workers: 2, folder: null}
n: 4
crop: 256
seed: 0
output: null  # default: experiments/world/real_vs_synthetic.png (and _stats.png, image_stats.csv beside it)
world_patches: 30  # the configured map's nadir patches (the default world's) in the statistics
stats_crops: 120   # real crops in the statistics
scene_render: null  # the scenes' rendering draws, as train_detector_real's task.scene_render (e.g. texture: [0.1, 0.3])

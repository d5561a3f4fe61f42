# Render and label the datasets of `data` (see conf/data/) with `camera`, `map` and `catalog`.
_target_: trn.tasks.make_datasets.run
_partial_: true
splits: [train, test, trajectory, characterization]

# Primary config of `python -m trn.run`. Pick a task (`task=info`) or a whole paper experiment
# (`+experiment=mc_5km`; experiment files hold only deltas). Nothing here names `experiment`:
# listing `experiment: null` would break `+experiment=NAME`.
defaults:
  - _self_
  - paths: default
  - hydra: default
  - logger: mlflow
  - camera: ortho
  - map: lroc_color
  - catalog: lroc_head
  - world: moonlike  # its map is world_sensed (conf/world/moonlike.yaml); world=synthetic: the Moon before issue 15
  - data: paper
  - detector: cnn_moon  # the detector for both Moons (models/unetpp_moon_cpu); detector=cnn: the synthetic-Moon one
  - measurement: simulated
  - matcher: hungarian
  - filter: ekf
  - task: info

# Label of this job: the MLflow experiment and the run folders are named after it.
# Experiment configs set their own; by default it is the task's name.
name: ${trn.choice:task}

# Metric the job returns to Hydra (what an Optuna/Nevergrad sweeper optimises); null returns nothing.
objective: null

# Free-form MLflow tags for this job, e.g. `+tags.note=baseline`.
tags: {}

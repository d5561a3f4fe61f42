# @package _global_
# One detector for the real Moon and the synthetic one (issue 15, item 4): the real-image detector
# (models/unetpp_real_cpu, trained on domain-randomised scenes) fine-tuned on those scenes together with the
# moonlike world's `train` patches (outside the held-out 150-180 E band), each patch under its own random sun
# and sensor (map=world_sensed_random), centernet targets from the world's catalog -- so it learns the
# catalog's centres and the crowded, saturated highlands beside the scenes' variety. Model selection on nac_dev's
# F1 as train_detector_real (scored, never trained on); every epoch kept, to score each on the band too.
#   python -m trn.run +experiment=train_detector_world
defaults:
  - train_detector_real
  - override /world: moonlike
  - override /map: world_sensed_random
  - _self_

name: train_detector_world
task:
  data_source: scenes+dataset
  scene_bank: {n: 1200}
  init_from: ${paths.root_dir}/models/unetpp_real_cpu/detector.ckpt
  keep_epochs: true
model:
  lr: 5.0e-4
  cosine: true
trainer:
  max_epochs: 4
  max_time: "00:01:30:00"

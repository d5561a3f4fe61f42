# @package _global_
# The paper's global sensor characterization (Sec. IV-C): the shipped detector on 6,500 images uniform
# over the sphere, matched to the catalog within 2 px. `make characterize`. Scale out:
#   python -m trn.run -m +experiment=characterize_6500 characterize.shard=0,1,2,3 characterize.num_shards=4 \
#       hydra/launcher=joblib          # then once more without the shard to merge (instant: all cached)
defaults:
  - override /task: characterize

name: characterize_6500

characterize:
  publish_dir: ${paths.root_dir}/experiments/characterize_6500

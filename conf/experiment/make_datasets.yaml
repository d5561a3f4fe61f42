# @package _global_
# The paper's train / trajectory / characterization datasets: `make data`.
defaults:
  - override /task: make_datasets

name: make_datasets

# @package _global_
# Ablation: long_horizon trained in the default environment only, not a Table 1 cell per episode.
defaults:
  - long_horizon

train:
  cells: default

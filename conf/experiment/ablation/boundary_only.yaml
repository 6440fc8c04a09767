# @package _global_
# One knob against ablation/state_observation: W_l = 0, so Eq. (state) carries the boundary only. The weights enter
# Eq. (state) alone: with the default observation they are refused.
defaults:
  - ablation/state_observation

env:
  lidar_weight: 0.0

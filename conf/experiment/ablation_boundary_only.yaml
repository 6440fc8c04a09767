# @package _global_
# Ablation: W_l = 0, the state carries the boundary only (the LIDAR is ignored).
env:
  lidar_weight: 0.0

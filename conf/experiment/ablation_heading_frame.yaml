# @package _global_
# Ablation: rays in the evader's heading frame (the paper's Fig. 4 axis) instead of the world frame.
env:
  ray_frame: heading

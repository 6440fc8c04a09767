# @package _global_
# Ablation: a coarser LIDAR, N_s = 36 (10-degree spacing: a 1 m pursuer beyond 11.5 m can fall between rays).
env:
  n_rays: 36

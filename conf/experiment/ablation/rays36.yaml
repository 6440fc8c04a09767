# @package _global_
# One knob against the default: a coarser LIDAR, N_s = 36 rays (10 degrees apart: a 1 m pursuer beyond 11.5 m can
# fall between two rays).
env:
  n_rays: 36

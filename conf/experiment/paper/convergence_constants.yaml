# @package _global_
# The constants the paper's convergence section lists: R_e = 40 m (R' = 4), d_b^max = 200 m, gamma = 0.001.
sensing_ratio: 4.0
env:
  max_boundary_distance: 200.0
agent:
  sac:
    gamma: 0.001

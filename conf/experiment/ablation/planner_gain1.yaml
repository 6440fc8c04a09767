# @package _global_
# One knob against the default: the planner's boundary gain k_b = 1 (= k_p) instead of 10 (planner=pfm_kb1).
defaults:
  - override /planner: pfm_kb1

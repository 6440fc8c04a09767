# @package _global_
# Table 1 row: V' = 1.5, R' = 1.5 (docs/spec.md §4: pursuers' Vp_max = 15 / V', evader's R_e = 10 * R').
speed_ratio: 1.5
sensing_ratio: 1.5

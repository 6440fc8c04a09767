# @package _global_
# Table 1 row: V' = 2.0, R' = 1.0 (docs/spec.md §4: pursuers' Vp_max = 15 / V', evader's R_e = 10 * R').
speed_ratio: 2.0
sensing_ratio: 1.0

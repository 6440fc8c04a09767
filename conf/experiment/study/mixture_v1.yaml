# @package _global_
# study/mixture trained on the ten Table 1 cells with V' = 1 only (beyond the paper, docs/results/benchmark.md):
# pursuers as fast as the evader in every episode, where the interceptors are hardest to escape.
defaults:
  - /experiment/study/mixture

train:
  cells: table1_v1

# @package _global_
# study/actor_alone trained against a mixture of pursuit strategies (beyond the paper, docs/results/benchmark.md):
# each episode's pursuers play one of the paper's, intercepting, guarding and converging, drawn uniformly.
defaults:
  - /experiment/study/actor_alone
  - override /pursuit: mixture

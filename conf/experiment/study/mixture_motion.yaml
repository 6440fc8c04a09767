# @package _global_
# study/mixture with the echoes' motion in the observation (beyond the paper, docs/results/benchmark.md): the
# channels and the previous step's D_l, so the actor alone sees which way the pursuers move, which an intercepting
# pursuer's lead depends on.
defaults:
  - /experiment/study/mixture

env:
  observation: motion

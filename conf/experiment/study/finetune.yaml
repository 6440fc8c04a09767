# @package _global_
# RL fine-tuning of a distilled actor (beyond the paper, docs/results/benchmark.md): SAC alone (agent=iac: no
# scaffold, no imitation) starts from train.init_from, a study/actor_alone run (by default the committed one of seed
# 0; a path relative to where the command runs), and trains 200 episodes on the ten V' = 1 cells against the
# intercepting pursuers.
defaults:
  - override /agent: iac
  - override /pursuit: intercept

train:
  episodes: 200
  cells: table1_v1
  init_from: results/paper/models/actor_alone_seed0

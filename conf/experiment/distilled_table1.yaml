# @package _global_
# experiment=distilled (300 episodes) trained across Table 1: a cell (pursuers, V', R') drawn per episode
# (train.cells=table1), so the actor copies the planner where pursuers are as fast as the evader too. One config
# value apart from experiment=distilled; README, "The actor alone".
defaults:
  - distilled

train:
  cells: table1

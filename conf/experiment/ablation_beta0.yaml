# @package _global_
# Ablation: beta = 0, the planner acts whenever it predicts a better reward than the actor.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    beta: 0.0

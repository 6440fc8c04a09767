# @package _global_
# Ablation: beta = 0, the planner acts whenever it predicts a better reward than the actor.
agent:
  name: sr2l
  scaffold:
    beta: 0.0

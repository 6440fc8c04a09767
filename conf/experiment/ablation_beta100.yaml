# @package _global_
# Ablation: beta = 100, the planner acts only when the actor's predicted regret is over twice its own.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    beta: 100.0

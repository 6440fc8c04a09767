# @package _global_
# Ablation: beta = 10 (the earlier default), the planner acts only where the actor's predicted return is worse by
# more than 10 percent. The default 0 lets the better of the two predictions act (README, Deviations).
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    beta: 10.0

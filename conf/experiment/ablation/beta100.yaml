# @package _global_
# One knob against the default: beta = 100, the planner acts only where the actor's predicted regret is over twice
# the planner's.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    beta: 100.0

# @package _global_
# One knob against the default: beta = 10, the planner acts only where the actor's predicted return is worse than
# the planner's by more than 10 percent (Eq. diff). The default beta = 0 lets the better prediction act.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    beta: 10.0

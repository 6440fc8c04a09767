# @package _global_
# One knob against the default: the scaffold is not distilled into the actor (agent.scaffold.imitate = 0, as in the
# paper).
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    imitate: 0.0

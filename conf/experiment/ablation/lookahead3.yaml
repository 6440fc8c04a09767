# @package _global_
# One knob against the default: the comparator over three steps (the action, then the planner's; pursuers at their
# sensed velocity; a predicted capture costs agent.scaffold.lookahead_capture_cost) instead of two.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    lookahead: 3

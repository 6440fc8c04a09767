# @package _global_
# Ablation (beyond the paper): the scaffold's comparator over a longer horizon. Each action is scored by its
# predicted return over 3 steps (the action, then the planner's; pursuers at their sensed velocity; a predicted
# capture costs agent.scaffold.lookahead_capture_cost) instead of the default 2 (experiment=paper: Algorithm 1's
# one step). cep/agents/lookahead.py.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    lookahead: 3

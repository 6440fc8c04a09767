# @package _global_
# Ablation (beyond the paper): distil the scaffold, one extra actor step on |mu(s) - a_p|^2 over the states where
# the planner took over (agent.scaffold.imitate = lambda = 1), on the paper's one-step SR2L.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    imitate: 1.0

# @package _global_
# Ablation (beyond the paper): distil the scaffold, one extra actor step on |mu(s) - a_p|^2 over the states where
# the planner took over (agent.scaffold.imitate = lambda = 1), on the paper's one-step SR2L. The default since
# 2026-12-16, so today this is the default itself; its ablation row was measured when the default was 0
# (agent.scaffold.imitate=0 is today's ablation the other way).
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    imitate: 1.0

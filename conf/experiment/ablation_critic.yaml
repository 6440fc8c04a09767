# @package _global_
# Ablation: compare the actor's and the planner's actions by the critic's min twin Q, not the estimator
# (one step: the critic has no lookahead).
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    comparator: critic
    lookahead: 1

# @package _global_
# Ablation: compare the actor's and the planner's actions by the critic's min twin Q, not the estimator.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    comparator: critic

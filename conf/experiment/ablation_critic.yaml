# @package _global_
# Ablation: compare the actor's and the planner's actions by the critic's min twin Q, not the estimator.
agent:
  name: sr2l
  scaffold:
    comparator: critic

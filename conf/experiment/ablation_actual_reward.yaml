# @package _global_
# Ablation: when the planner acts, store its executed action with the env's actual reward.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    store_action: executed
    planner_reward: actual

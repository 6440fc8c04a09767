# @package _global_
# Ablation: when the planner acts, store its executed action with the env's actual reward.
agent:
  name: sr2l
  scaffold:
    store_action: executed
    planner_reward: actual

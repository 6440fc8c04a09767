# @package _global_
# One knob against ablation/store_executed: where the planner acts, its executed action is stored with the env's
# actual reward instead of the penalised one.
defaults:
  - ablation/store_executed

agent:
  scaffold:
    planner_reward: actual

# @package _global_
# experiment=actor_alone trained under the long-horizon formulation (experiment=long_horizon: true transitions
# with the env's own reward, a capture charged the regret still to come), then distilled the same way: the actor
# target's "long-horizon configuration" (README, "The actor alone"). ~20 minutes on one core here. The discount is
# 0.8, not long_horizon's 0.95: measured on 3 seeds, the actor alone at or above PFM in 25 / 23 / 23 cells at 0.8
# against 22 / 19 / 22 at 0.95 (outputs/report/actor_alone_long_horizon_3seeds/).
defaults:
  - actor_alone
  - long_horizon

agent:
  sac:
    gamma: 0.8

# @package _global_
# study/actor_alone trained under study/long_horizon's formulation (true transitions, the horizon capture penalty),
# with a discount of 0.8, then distilled the same way.
defaults:
  - study/actor_alone
  - study/long_horizon

agent:
  sac:
    gamma: 0.8

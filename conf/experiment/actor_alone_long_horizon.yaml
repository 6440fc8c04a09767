# @package _global_
# experiment=actor_alone trained under the long-horizon formulation (experiment=long_horizon: true transitions
# with the env's own reward, gamma 0.95, a capture charged the regret still to come), then distilled the same way:
# the actor target's "long-horizon configuration" (README, "The actor alone"). ~20 minutes on one core here.
defaults:
  - actor_alone
  - long_horizon

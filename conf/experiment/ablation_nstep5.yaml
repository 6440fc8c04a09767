# @package _global_
# Ablation: long_horizon with 5-step returns in the critic's target (SB3's NStepReplayBuffer).
defaults:
  - long_horizon

agent:
  sac:
    n_steps: 5

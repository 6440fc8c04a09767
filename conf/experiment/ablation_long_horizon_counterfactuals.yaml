# @package _global_
# Ablation: long_horizon with counterfactual reflection, K = 4 (reward=env labels: the executed transition corrected
# by the estimator's one-step difference, predicted captures charged the horizon penalty).
defaults:
  - long_horizon
  - override /agent: sr2l

agent:
  scaffold:
    counterfactuals: 4

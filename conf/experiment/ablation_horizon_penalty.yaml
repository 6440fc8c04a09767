# @package _global_
# Ablation: long_horizon without its capture penalty tied to the horizon (gamma 0.95, env rewards, table cells).
defaults:
  - long_horizon

train:
  capture_penalty: "0"

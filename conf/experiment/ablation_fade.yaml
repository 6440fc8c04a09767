# @package _global_
# Ablation: the scaffold fades out linearly over the first 5000 env steps (about 50 episodes).
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    fade_steps: 5000
    fade: linear

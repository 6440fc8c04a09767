# @package _global_
# Ablation: the scaffold fades out linearly over the first 5000 env steps (about 50 episodes).
agent:
  name: sr2l
  scaffold:
    fade_steps: 5000
    fade: linear

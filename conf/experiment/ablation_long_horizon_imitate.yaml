# @package _global_
# Ablation: long_horizon with the scaffold distilled into the actor (agent.scaffold.imitate = 1).
defaults:
  - long_horizon
  - override /agent: sr2l

agent:
  scaffold:
    imitate: 1.0

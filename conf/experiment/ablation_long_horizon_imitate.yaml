# @package _global_
# Ablation: long_horizon with the scaffold distilled into the actor (agent.scaffold.imitate = 1; the default since
# 2026-12-16, so today the same as experiment=long_horizon).
defaults:
  - long_horizon
  - override /agent: sr2l

agent:
  scaffold:
    imitate: 1.0

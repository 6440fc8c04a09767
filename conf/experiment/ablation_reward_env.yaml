# @package _global_
# Ablation: the buffer gets true transitions (the executed action with the env's reward, terminal included)
# instead of Algorithm 1's one-step estimates; with the paper's gamma = 0.001 on its own.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    store_action: executed
    reward: env

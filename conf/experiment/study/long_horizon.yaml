# @package _global_
# A long-horizon SR2L (beyond the paper): true transitions (the executed action with the env's own reward), a discount
# of 0.95, a capture charged the regret still to come (cep/runs/shaping.py), and a Table 1 cell per episode, so that
# the danger the one-step reward misses is in the training data.
defaults:
  - override /agent: sr2l

agent:
  sac:
    gamma: 0.95
  scaffold:
    store_action: executed
    reward: env
train:
  capture_penalty: horizon
  cells: table1

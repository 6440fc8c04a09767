# @package _global_
# Ablation: the literal reading of Algorithm 1 and SPEC 3: the buffer stores the executed (planner's)
# action with the penalised reward r_r - |r_p - r_r|.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    store_action: executed

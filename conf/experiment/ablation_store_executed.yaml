# @package _global_
# Ablation: the literal reading of Algorithm 1 and SPEC 3: the buffer stores the executed (planner's)
# action with the penalised reward r_r - |r_p - r_r|.
agent:
  name: sr2l
  scaffold:
    store_action: executed

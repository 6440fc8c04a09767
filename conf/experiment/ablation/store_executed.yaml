# @package _global_
# One knob against the default: Algorithm 1 read literally, the buffer stores the executed (planner's) action with
# the penalised reward r_r - |r_p - r_r| of Eq. (scaf_reward). The default stores the actor's own action with it.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    store_action: executed

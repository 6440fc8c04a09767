# @package _global_
# SR2L as the paper writes Algorithm 1: the actor's and the planner's actions compared by their predicted one-step
# rewards, the paper's observation (Eq. state), no distillation into the actor, and [64, 64] nets (the paper gives
# none). The package's defaults differ in these four values; docs/deviations.md gives each reason.
defaults:
  - override /agent: sr2l

env:
  observation: state

agent:
  scaffold:
    lookahead: 1
    imitate: 0.0
  sac:
    net_arch: [64, 64]

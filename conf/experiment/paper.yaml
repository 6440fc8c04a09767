# @package _global_
# SR2L as the paper writes Algorithm 1: the actor's and the planner's actions compared by their predicted one-step
# rewards, the paper's observation (Eq. state), no distillation, and [64, 64] nets (the paper gives none; the
# package's earlier default). The package's default scores the two actions over two steps
# (agent.scaffold.lookahead=2), sees D_l and D_b side by side (env.observation=channels) and distils the planner
# into a [256, 256] actor (agent.scaffold.imitate=1): the README's Deviations give the reasons and the measurements.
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

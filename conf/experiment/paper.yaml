# @package _global_
# SR2L as the paper writes Algorithm 1: the actor's and the planner's actions compared by their predicted one-step
# rewards. The package's default scores them over two steps (agent.scaffold.lookahead=2, beyond the paper): the
# README's Deviations give the reason and the measurement.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    lookahead: 1

# @package _global_
# The actor that outgrows its scaffold (README, "The actor alone"), trained for 300 episodes (~13 minutes on one
# core here). Its first three values are the package's defaults since 2026-12-16 (they stay here so that this
# experiment keeps meaning what it measured): the scaffold distilled into the actor (agent.scaffold.imitate = 1),
# the two sensors side by side instead of summed (env.observation = channels), [256, 256] nets.
defaults:
  - override /agent: sr2l

env:
  observation: channels

agent:
  scaffold:
    imitate: 1.0
  sac:
    net_arch: [256, 256]

train:
  episodes: 300

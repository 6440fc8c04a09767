# @package _global_
# Beyond the paper: an actor that outgrows its scaffold (README, "The actor alone"). The scaffold distilled into the
# actor (agent.scaffold.imitate = 1) with the two sensors side by side instead of summed (env.observation = channels),
# [256, 256] nets and 300 episodes (~13 minutes on one core here).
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

# @package _global_
# One knob against the default: [64, 64] hidden layers for SAC's actor and critics instead of [256, 256].
agent:
  sac:
    net_arch: [64, 64]

# @package _global_
# A whole run in well under a minute: a few short episodes, tiny nets, a small evaluation.
train:
  episodes: 3
  checkpoint_every: 2
  progress_bar: false
eval:
  episodes: 8
  batch: 8
env:
  t_max: 100
agent:
  sac:
    learning_starts: 20
    batch_size: 16
    buffer_size: 2000
    net_arch: [16, 16]

# @package _global_
# The convergence study's settings (paper Fig. 5, scripts/convergence.py): the actor alone evaluated every 5
# training episodes on the first 100 seeds of the evaluation bank; they change nothing the run learns.
train:
  eval_every: 5
  eval_episodes: 100
  checkpoint_every: 100

# @package _global_
# The paper's convergence study (Fig. 5), shared settings: the actor alone is evaluated every 25
# episodes. scripts/convergence.py runs it: SR2L and IAC over 3 seeds, then the figure and table.
train:
  eval_every: 25
  eval_episodes: 100
  checkpoint_every: 100

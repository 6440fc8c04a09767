# @package _global_
# The actor that plays alone (beyond the paper, docs/results/actor-alone.md): 300 episodes, a Table 1 cell per
# episode, the comparator's choice copied into the actor on every step, then the run's deployed policy copied into
# the actor by DAgger after training (cep/runs/distil.py: 4 rounds of 500 episodes across Table 1, the direction
# loss). Its deployed policy is the distilled actor with its scaffold.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    imitate_on: every_step

train:
  episodes: 300
  cells: table1
  distil_rounds: 4
  distil_episodes: 500
  distil_epochs: 10
  distil_lr: 1.0e-4
  distil_loss: direction

# @package _global_
# The best actor alone measured (README, "The actor alone"): experiment=distilled_table1 with the comparator's choice
# copied on every step through a four-step comparator, then the deployed policy copied into the actor by DAgger after
# training (cep.runs.distil: 4 rounds of 500 episodes across Table 1, the direction loss). ~20 minutes on one core
# here (training 879-977 s, the distillation 206-233 s). The deployed policy is the distilled actor with its scaffold.
defaults:
  - distilled_table1
  - override /agent: sr2l

agent:
  scaffold:
    imitate_on: every_step
    lookahead: 4

train:
  distil_rounds: 4
  distil_episodes: 500
  distil_epochs: 10
  distil_lr: 1.0e-4
  distil_loss: direction

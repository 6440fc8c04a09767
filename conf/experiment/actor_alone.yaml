# @package _global_
# The best actor alone measured (README, "The actor alone"): experiment=distilled_table1 with the comparator's choice
# copied on every step (the default two-step comparator), then the deployed policy copied into the actor by DAgger
# after training (cep.runs.distil: 4 rounds of 500 episodes across Table 1, the direction loss). ~20 minutes on one
# core here (the whole of cep.train 1,208-1,279 s, the distillation 171-182 s of it). The deployed policy is the
# distilled actor with its scaffold. Measured first with agent.scaffold.lookahead=4 (at or above PFM in 23 / 24 / 24
# cells against two steps' 25 / 25 / 24), so the lookahead is written out.
defaults:
  - distilled_table1
  - override /agent: sr2l

agent:
  scaffold:
    imitate_on: every_step
    lookahead: 2

train:
  distil_rounds: 4
  distil_episodes: 500
  distil_epochs: 10
  distil_lr: 1.0e-4
  distil_loss: direction

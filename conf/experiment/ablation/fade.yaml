# @package _global_
# One knob against the default: the scaffold fades out, consulted with a probability falling linearly from 1 to 0
# over the first 5000 env steps (about 50 episodes); after that the actor acts alone.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    fade_steps: 5000
    fade: linear

# @package _global_
# Jump-start RL on SR2L (beyond the paper, docs/results/benchmark.md): the scaffold acts on the first
# t_max * (1 - t / fade_steps) steps of each episode and its take-overs are imitated, the actor on the rest; from
# step 20,000 (about episode 235 of 300, a Table 1 cell per episode) the actor alone trains and deploys.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    fade: jump_start
    fade_steps: 20000

train:
  episodes: 300
  cells: table1

# @package _global_
# One knob against the default: the paper's comparator, the two actions' predicted one-step rewards, instead of
# their predicted returns over two steps.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    lookahead: 1

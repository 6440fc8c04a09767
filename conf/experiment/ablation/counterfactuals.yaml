# @package _global_
# One knob against the default (beyond the paper): counterfactual reflection, K = 4 extra actions per visited state
# labelled by the one-step estimator, in a side replay buffer (cep/agents/counterfactual.py).
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    counterfactuals: 4

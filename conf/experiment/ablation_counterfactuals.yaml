# @package _global_
# Ablation (beyond the paper): counterfactual reflection, K = 4 extra actions per visited state labelled by the
# one-step estimator (cep/agents/counterfactual.py), on the paper's one-step SR2L.
defaults:
  - override /agent: sr2l

agent:
  scaffold:
    counterfactuals: 4

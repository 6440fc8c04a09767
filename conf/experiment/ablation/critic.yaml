# @package _global_
# One knob against ablation/one_step_comparator: the two actions compared by the critic's min twin Q instead of the
# reward estimator (the critic scores one step, so the lookahead is 1).
defaults:
  - ablation/one_step_comparator

agent:
  scaffold:
    comparator: critic

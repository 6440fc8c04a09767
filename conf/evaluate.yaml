# python -m cep.evaluate [model=<run folder>] [agent=planner] [pursuers=...] [ratios=v1_r1] [eval.policy=actor] ...
# The schema, with a comment documenting every key, is cep/runs/config.py (EvaluateRun). Groups override this file.
defaults:
  - evaluate_schema
  - run_dirs
  - _self_
  - arena: rect200
  - agent: sr2l
  - planner: pfm
  - pursuit: paper
  - ratios: null
  - experiment: null
  - sweep: null
  - debug: null
  - override hydra/help: cep_evaluate

hydra:
  job:
    name: evaluate

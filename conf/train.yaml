# python -m cep.train [agent=iac|sr2l|planner] [arena=...] [pursuers=30] [speed_ratio=1.5] [sensing_ratio=1.5] ...
# The schema, with a comment documenting every key, is cep/runs/config.py (TrainRun). Groups override this file.
defaults:
  - train_schema
  - run_dirs
  - _self_
  - arena: rect200
  - agent: sr2l
  - planner: pfm
  - pursuit: paper
  - ratios: null
  - experiment: null
  - debug: null
  - override hydra/help: cep_train

hydra:
  job:
    name: train

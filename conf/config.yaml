# python -m cep.train    [agent=iac|sr2l|pfm] [arena=...] [pursuers=30] [speed_ratio=1.5] [sensing_ratio=1.5] ...
# python -m cep.evaluate [model=<run folder>] [agent=pfm] [pursuers=...] [ratios=v1_r1] ...
# The schema, with a comment documenting every key, is cep/config.py. Groups override this file.
defaults:
  - base_config
  - _self_
  - arena: rect200
  - agent: sr2l
  - ratios: null
  - experiment: null
  - debug: null

pursuers: 30
seed: 0
torch_threads: 1

hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${hydra.job.name}_${agent.name}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}_${hydra.job.name}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  job:
    config:
      override_dirname:
        exclude_keys: [hydra.launcher, debug, experiment, model]

# python -m cep.train [agent=iac|sr2l|pfm] [arena=...] [pursuers=30] [speed_ratio=1.5] [sensing_ratio=1.5] ...
# Schema and documentation of every key: cep/config.py.
defaults:
  - base_config
  - arena: rect200
  - agent: sr2l
  - experiment: null
  - debug: null
  - override hydra/job_logging: default
  - _self_

pursuers: 30
seed: 0
speed_ratio: 1.5
sensing_ratio: 1.5
torch_threads: 1

hydra:
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}_${agent.name}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d}/${now:%H-%M-%S}
    subdir: ${hydra.job.num}_${hydra.job.override_dirname}
  job:
    config:
      override_dirname:
        exclude_keys: [hydra.launcher, debug, experiment]

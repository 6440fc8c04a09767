# python -m cep.train_pursuers [learn.timesteps=...] [planner=...] [learn.evader_model=<run>] [pursuers=30] ...
# Pursuers that learn: one shared PPO policy for every pursuer, against a fixed evader. The schema, with a comment
# documenting every key, is cep/runs/config.py (PursuersRun). Groups override this file.
defaults:
  - train_pursuers_schema
  - run_dirs
  - _self_
  - arena: rect200
  - planner: pfm
  - ratios: null

hydra:
  job:
    name: train_pursuers
  run:
    dir: outputs/${now:%Y-%m-%d}/${now:%H-%M-%S}_train_pursuers

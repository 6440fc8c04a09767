# @package _global_
# The paper's Table 1: pursuers 10..50 x its five (V', R') pairs = 25 cells, 1000 episodes each, in parallel
# (joblib). One policy, trained in the default environment, evaluated in every cell:
#   python -m cep.evaluate -m sweep=table1 agent=sr2l model=<run folder>
#   python -m cep.evaluate -m sweep=table1 agent=planner eval.bank=test
# Cells land in outputs/table1/<agent>/V<v>_R<r>_m<pursuers>/; a re-run skips finished cells.
defaults:
  - override /hydra/launcher: joblib

eval:
  episodes: 1000

hydra:
  sweep:
    dir: outputs/table1/${agent.name}
    subdir: V${speed_ratio}_R${sensing_ratio}_m${pursuers}
  sweeper:
    params:
      pursuers: 10,20,30,40,50
      ratios: v1_r1,v1_r2,v15_r15,v2_r1,v2_r2

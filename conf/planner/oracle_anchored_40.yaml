# The anchored oracle (conf/planner/oracle_anchored.yaml) looking 40 steps ahead, not 20: a trap that closes up to
# 40 steps away is seen, so the actor is corrected earlier, where a held heading still has room to escape it.
# A distillation's teacher only: train.distil_teacher=oracle_anchored_40.
_target_: cep.agents.planner.AnchoredOracle
headings: 8
horizon: 40
hold: 5

# The oracle as a correction of a trained actor (not deployable; a distillation's teacher only:
# train.distil_teacher=oracle_anchored): the actor's own action unless its own rollout on the true simulator
# (`horizon` steps) is captured and one of `headings` directions, held `hold` steps and then the actor, is not.
_target_: cep.agents.planner.AnchoredOracle
headings: 8
horizon: 20
hold: 5

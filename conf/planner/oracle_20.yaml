# The oracle at budget 20 (4 headings x 5 steps a decision): the cheapest budget measured that is a ceiling against
# intercepting pursuers at 50 pursuers, V' = R' = 1 (docs/results/oracle.md). Not deployable (agent=planner, or a
# distillation's teacher: train.distil_teacher=oracle_20).
_target_: cep.agents.planner.Oracle
headings: 4
horizon: 5
hold: null
then: null

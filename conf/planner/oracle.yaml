# The oracle: plans on the true simulator (restored snapshots of the episode), so it is not deployable; an upper
# reference. Of `headings` evenly spaced directions, the one whose rollout (held `hold` steps, then `then`, to
# `horizon` steps) does best; budget = headings x horizon simulated steps a decision. Plays alone (agent=planner).
_target_: cep.agents.planner.Oracle
headings: 16
horizon: 20
hold: null
then: null

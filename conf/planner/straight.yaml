# Straight to the nearest boundary point at full speed, ignoring every pursuer.
_target_: cep.agents.planner.StraightToBoundary

# The potential field (Eq. F_net), SR2L's default scaffold: repulsion k_p / d^2 from each sensed pursuer,
# attraction k_b / d_b^2 to the nearest boundary point (only k_b / k_p matters).
_target_: cep.agents.planner.PotentialField
k_p: 1.0
k_b: 10.0

# The potential field with equal gains, k_b = k_p = 1 (the paper gives none): it stalls between slow pursuers.
_target_: cep.agents.planner.PotentialField
k_p: 1.0
k_b: 1.0
name: pfm_kb1

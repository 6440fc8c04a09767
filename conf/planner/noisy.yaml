# A planner made worse by one knob: with probability p a uniformly random action instead of base's (a fixed
# function of the seed and the state, so runs repeat). base is any planner config; the potential field here.
_target_: cep.agents.planner.Noisy
p: 0.3
seed: 0
base:
  _target_: cep.agents.planner.PotentialField
  k_p: 1.0
  k_b: 10.0

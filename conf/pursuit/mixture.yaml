# One strategy per episode, drawn uniformly from pursuit.strategies (the same seed meets the same one).
_target_: cep.sim.pursuit.Mixture
strategies: [paper, intercept, guard, converge]

# Chase the evader's predicted interception point (its last velocity held) instead of its position.
_target_: cep.sim.pursuit.Intercept

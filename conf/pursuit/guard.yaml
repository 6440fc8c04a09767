# Hold stations at equal arc length along the boundary, `inset` metres inside it, chasing only what comes near.
_target_: cep.sim.pursuit.Guard
inset: 5.0

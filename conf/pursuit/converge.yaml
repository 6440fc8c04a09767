# Cooperative: a sighting is shared with the team-mates within `radius` metres, who all converge on it at Vp_max.
_target_: cep.sim.pursuit.Converge
radius: 30.0

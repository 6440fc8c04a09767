# Heading search: of the potential field's direction and `headings` evenly spaced ones, the one nearest the boundary
# after `steps` steps held while every sensed pursuer, assumed to chase it head-on at the fastest sensed speed, stays
# `margin` metres away (the safest where none does).
_target_: cep.agents.planner.HeadingSearch
headings: 16
steps: 5
k_p: 1.0
k_b: 10.0
margin: 3.0

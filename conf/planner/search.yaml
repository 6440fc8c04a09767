# Heading search: the potential field's direction or one of `headings` evenly spaced ones, whichever the
# estimator predicts best over `steps` steps held (a predicted capture costing `capture_cost` more).
_target_: cep.agents.planner.HeadingSearch
headings: 16
steps: 5
k_p: 1.0
k_b: 10.0
capture_cost: 10.0

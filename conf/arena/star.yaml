# Non-convex: a five-pointed star, tips at 110 m, notches at 55 m.
kind: star
n_points: 5
outer_radius: 110.0
inner_radius: 55.0

# A regular hexagon of circumradius 110 m.
kind: regular_polygon
n_sides: 6
radius: 110.0

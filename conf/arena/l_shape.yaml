# Non-convex: a 200 m square without its top-right 80 m x 80 m corner.
kind: l_shape
size: 200.0
notch: 80.0

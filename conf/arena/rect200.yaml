# The paper's arena: 200 m x 200 m centred on the origin.
kind: rectangle
width: 200.0
height: 200.0

# Any simple polygon as a vertex list; override it: arena=vertices 'arena.vertices=[[-100,-80],[120,-80],[60,90],[-90,100]]'
kind: vertices
vertices: [[-100.0, -80.0], [120.0, -80.0], [60.0, 90.0], [-90.0, 100.0]]

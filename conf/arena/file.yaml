# A polygon from a WKT or GeoJSON file: arena=file arena.path=/path/to/arena.wkt
kind: file
path: ???

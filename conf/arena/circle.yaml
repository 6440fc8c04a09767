# Li 2016's circular confinement, radius 100 m, as a 64-sided polygon.
kind: circle
radius: 100.0
resolution: 64

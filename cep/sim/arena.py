"""Confinement arenas: named shapes, vertex lists and files, validated into shapely polygons.

Geometry only (shapely + numpy); nothing here knows about pymunk. Every arena is checked
before use and refused with a ``ValueError`` that names the problem; nothing is repaired.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon, box, shape
from shapely.validation import explain_validity

from cep.sim import checks
from cep.sim.geometry import Boundary, clear_of_boundary

def rectangle(width: float = 200.0, height: float = 200.0, center: Sequence[float] = (0.0, 0.0)) -> Polygon:
    """An axis-aligned ``width`` x ``height`` rectangle centred on ``center`` (the paper's arena)."""
    checks.positive("width", width)
    checks.positive("height", height)
    cx, cy = center
    return box(cx - width / 2, cy - height / 2, cx + width / 2, cy + height / 2)


def regular_polygon(n_sides: int, radius: float, center: Sequence[float] = (0.0, 0.0),
                    rotation: float = 0.0) -> Polygon:
    """A regular ``n_sides``-gon with circumradius ``radius``; a first vertex at angle ``rotation``."""
    checks.integer("n_sides", n_sides, low=3)
    checks.positive("radius", radius)
    angles = rotation + 2 * math.pi * np.arange(int(n_sides)) / int(n_sides)
    return Polygon(np.column_stack([center[0] + radius * np.cos(angles), center[1] + radius * np.sin(angles)]))


def circle(radius: float = 100.0, resolution: int = 64, center: Sequence[float] = (0.0, 0.0)) -> Polygon:
    """A circular confinement (Li 2016) as a regular polygon with ``resolution`` sides."""
    checks.integer("resolution", resolution, low=3)
    return regular_polygon(resolution, radius, center)


def l_shape(size: float = 200.0, notch: float = 80.0, center: Sequence[float] = (0.0, 0.0)) -> Polygon:
    """A ``size`` x ``size`` square with its top-right ``notch`` x ``notch`` quarter removed (non-convex)."""
    checks.positive("size", size)
    checks.number("notch", notch, low=0.0, high=size, low_open=True, high_open=True)
    h = size / 2
    cx, cy = center
    pts = [(-h, -h), (h, -h), (h, h - notch), (h - notch, h - notch), (h - notch, h), (-h, h)]
    return Polygon([(cx + x, cy + y) for x, y in pts])


def star(n_points: int = 5, outer_radius: float = 110.0, inner_radius: float = 55.0,
         center: Sequence[float] = (0.0, 0.0)) -> Polygon:
    """A star with ``n_points`` tips at ``outer_radius`` and notches at ``inner_radius`` (non-convex)."""
    checks.integer("n_points", n_points, low=3)
    checks.positive("outer_radius", outer_radius)
    checks.number("inner_radius", inner_radius, low=0.0, high=outer_radius, low_open=True, high_open=True)
    k = np.arange(2 * int(n_points))
    radii = np.where(k % 2 == 0, outer_radius, inner_radius)
    angles = math.pi / 2 + math.pi * k / int(n_points)
    return Polygon(np.column_stack([center[0] + radii * np.cos(angles), center[1] + radii * np.sin(angles)]))


def from_vertices(vertices: Sequence[Sequence[float]]) -> Polygon:
    """A polygon from a plain list of ``[x, y]`` vertices (closing vertex optional)."""
    try:
        pts = np.asarray(vertices, dtype=float)
    except (TypeError, ValueError) as err:
        raise ValueError(f"arena vertices must be a list of [x, y] numbers: {err}") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"arena vertices must be a list of [x, y] pairs, got an array of shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError("arena vertices contain non-finite coordinates (NaN or inf)")
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(np.unique(pts, axis=0)) < 3:
        raise ValueError(f"arena needs at least 3 distinct vertices, got {len(np.unique(pts, axis=0))}")
    poly = Polygon(pts)
    validate_polygon(poly)
    return poly


def from_file(path: str | Path) -> Polygon:
    """A polygon from a WKT file (``.wkt``/``.txt``) or a GeoJSON file (geometry, Feature or FeatureCollection)."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"arena file not found: {path}")
    text = path.read_text()
    if path.suffix.lower() in (".json", ".geojson"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            raise ValueError(f"arena file {path} is not valid GeoJSON: {err}") from None
        if data.get("type") == "FeatureCollection":
            if len(data.get("features", [])) != 1:
                raise ValueError(f"arena file {path}: a FeatureCollection must hold exactly one feature")
            data = data["features"][0]
        if data.get("type") == "Feature":
            data = data.get("geometry") or {}
        try:
            geom = shape(data)
        except Exception as err:  # shapely raises several types for malformed GeoJSON
            raise ValueError(f"arena file {path}: cannot read the geometry: {err}") from None
    else:
        try:
            geom = shapely.from_wkt(text.strip())
        except shapely.errors.GEOSException as err:
            raise ValueError(f"arena file {path} is not valid WKT: {err}") from None
    if geom.geom_type != "Polygon":
        raise ValueError(f"arena file {path} must hold one Polygon, found a {geom.geom_type}")
    if len(geom.interiors):
        raise ValueError(f"arena file {path}: polygons with holes are not supported")
    return from_vertices(list(geom.exterior.coords))


def build_polygon(spec: str | Polygon | Sequence[Sequence[float]] | Mapping[str, Any]) -> Polygon:
    """Turn any arena description into a validated polygon.

    ``spec`` is a shapely ``Polygon``; a list of vertices; the name of a preset (``"rect200"``,
    ``"circle"``, ``"l_shape"``, ``"star"``); or a mapping ``{"kind": <one of ARENA_KINDS>, **params}``.
    """
    if isinstance(spec, Polygon):
        poly = from_vertices(list(spec.exterior.coords))
    elif isinstance(spec, str):
        if spec not in PRESETS:
            raise ValueError(f"unknown arena {spec!r}; presets are {sorted(PRESETS)}")
        poly = build_polygon(PRESETS[spec])
    elif isinstance(spec, Mapping):
        params = dict(spec)
        kind = params.pop("kind", None)
        if kind not in ARENA_KINDS:
            raise ValueError(f"unknown arena kind {kind!r}; choose one of {list(ARENA_KINDS)}")
        try:
            poly = ARENA_KINDS[kind](**params)
        except TypeError as err:
            raise ValueError(f"arena kind {kind!r}: bad parameters {sorted(params)}: {err}") from None
    else:
        poly = from_vertices(spec)
    validate_polygon(poly)
    return shapely.geometry.polygon.orient(poly, sign=1.0)  # counter-clockwise: outward normals known


#: kind -> builder, the ``kind`` of a mapping given to :func:`build_polygon`
ARENA_KINDS = {"rectangle": rectangle, "regular_polygon": regular_polygon, "circle": circle, "l_shape": l_shape,
               "star": star, "vertices": from_vertices, "file": from_file}

PRESETS: dict[str, dict[str, Any]] = {
    "rect200": {"kind": "rectangle", "width": 200.0, "height": 200.0},
    "circle": {"kind": "circle", "radius": 100.0, "resolution": 64},
    "l_shape": {"kind": "l_shape", "size": 200.0, "notch": 80.0},
    "star": {"kind": "star", "n_points": 5, "outer_radius": 110.0, "inner_radius": 55.0},
    "hexagon": {"kind": "regular_polygon", "n_sides": 6, "radius": 110.0},
}


def validate_polygon(poly: Polygon) -> None:
    """Raise ``ValueError`` naming the first problem of ``poly``; return silently when it is usable."""
    coords = np.asarray(poly.exterior.coords, dtype=float)
    if not np.all(np.isfinite(coords)):
        raise ValueError("arena has non-finite coordinates (NaN or inf)")
    if len(coords) - 1 < 3:
        raise ValueError(f"arena needs at least 3 vertices, got {len(coords) - 1}")
    if not poly.is_valid:
        raise ValueError(f"arena polygon is invalid: {explain_validity(poly)}")
    if not poly.area > 0:
        raise ValueError("arena has zero area (its vertices are collinear)")


@dataclass
class Arena:
    """A validated confinement ``polygon`` with its start region ``start`` (Omega) and boundary edges.

    ``edges`` is an ``(E, 2, 2)`` array of counter-clockwise boundary segments, the form the numpy
    sensors and the physics both use. ``max_boundary_distance`` is R_b: the largest distance from the
    start point to the boundary.
    """

    polygon: Polygon
    start: Polygon
    start_center: tuple[float, float]
    edges: np.ndarray
    max_boundary_distance: float
    _regions: dict = field(default_factory=dict, repr=False, compare=False)  # clearance -> pursuers' start box

    def __post_init__(self):
        self._boundary = Boundary(self.edges)
        self._start_box = np.array(self.start.bounds, dtype=np.float64)  # x0, y0, x1, y1

    @classmethod
    def build(cls, spec: Any, start_center: Sequence[float] = (0.0, 0.0), start_size: float = 20.0) -> "Arena":
        poly = build_polygon(spec)
        start_center = tuple(float(c) for c in start_center)
        if len(start_center) != 2 or not all(math.isfinite(c) for c in start_center):
            raise ValueError(f"start_center must be two finite numbers, got {start_center!r}")
        checks.positive("start_size", start_size)
        cx, cy = start_center
        start = box(cx - start_size / 2, cy - start_size / 2, cx + start_size / 2, cy + start_size / 2)
        if not poly.contains(start):
            raise ValueError(
                f"start region ({start_size} m square at {start_center}) is not wholly inside the arena "
                f"(bounds {tuple(round(b, 3) for b in poly.bounds)})"
            )
        ring = np.asarray(poly.exterior.coords, dtype=float)
        edges = np.stack([ring[:-1], ring[1:]], axis=1)
        r_b = float(np.max(np.hypot(ring[:-1, 0] - cx, ring[:-1, 1] - cy)))  # farthest boundary point is a vertex
        return cls(poly, start, start_center, edges, r_b)

    def sample_pursuer_positions(self, rng: np.random.Generator, n: int, clearance: float) -> np.ndarray:
        """``n`` points uniform in the arena minus the start region, at least ``clearance`` from the boundary."""
        box_lo, box_hi = self._region_box(clearance)
        boundary = self._boundary
        out = np.empty((0, 2))
        while len(out) < n:  # rejection sampling, compiled; the acceptance rate is the area ratio
            batch = rng.uniform(box_lo, box_hi, size=(max(2 * (n - len(out)), 16), 2))
            keep = clear_of_boundary(batch, boundary.a, boundary.e, boundary.inv_ee, clearance, self._start_box)
            out = batch[keep] if not len(out) else np.concatenate([out, batch[keep]])
        return out[:n]

    def _region_box(self, clearance: float) -> tuple[np.ndarray, np.ndarray]:
        """The bounding box of where pursuers may start; checked once per clearance that there is room."""
        found = self._regions.get(clearance)
        if found is None:
            region = self.polygon.buffer(-clearance).difference(self.start)
            if region.is_empty or region.area <= 0:
                raise ValueError(
                    f"no room for pursuers: the arena minus the start region, shrunk by {clearance} m, is empty")
            x0, y0, x1, y1 = region.bounds
            self._regions[clearance] = found = (np.array((x0, y0)), np.array((x1, y1)))
        return found

    def sample_evader_position(self, rng: np.random.Generator) -> np.ndarray:
        return rng.uniform(self._start_box[:2], self._start_box[2:])

"""Confinement arenas: named shapes, vertex lists and files, validated into shapely polygons.

Geometry only (shapely + numpy); nothing here knows about pymunk. Every arena is checked
before use and refused with a ``ValueError`` that names the problem; nothing is repaired. A bad
parameter (a builder's argument, a file path) is a :class:`cep.sim.checks.ParameterError` named by
that parameter; a bad polygon is a ``ValueError`` that says what is wrong with it.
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
from cep.sim.geometry import Boundary, keep_clear_points

#: the most vertices (edges) an arena may have, whatever its kind: every edge is a pymunk segment and every
#: boundary ray and nearest-point query tests every edge each step (~3.4 ms a step at 10,000 edges vs ~0.5 ms
#: at 64); a circle of 10,000 sides differs from a true circle by under 1e-7 of its radius
MAX_VERTICES = 10_000
#: the largest arena file read: 10,000 vertices of WKT or GeoJSON take well under 1 MB
MAX_FILE_BYTES = 16 * 2**20
#: every vertex within this distance of the origin (m; 500 times the paper's arena): positions are float64 and
#: rewards, differences of distances, keep ~1e-11 m; the physics parks its bodies at 1e6 m between episodes
MAX_EXTENT = 1e5


def _center(center: Any, name: str = "center") -> tuple[float, float]:
    """A point ``[x, y]`` of two finite numbers (ints or floats)."""
    ok = not isinstance(center, (str, bytes, Mapping)) and hasattr(center, "__len__") and len(center) == 2
    if ok:
        try:
            for c in center:
                checks.number(name, c)
        except checks.ParameterError:
            ok = False
    checks.require(ok, name, center, "must be two finite numbers [x, y]")
    return float(center[0]), float(center[1])


def rectangle(width: float = 200.0, height: float = 200.0, center: Sequence[float] = (0.0, 0.0)) -> Polygon:
    """An axis-aligned ``width`` x ``height`` rectangle centred on ``center`` (the paper's arena)."""
    checks.positive("width", width)
    checks.positive("height", height)
    cx, cy = _center(center)
    return box(cx - width / 2, cy - height / 2, cx + width / 2, cy + height / 2)


def regular_polygon(n_sides: int, radius: float, center: Sequence[float] = (0.0, 0.0),
                    rotation: float = 0.0) -> Polygon:
    """A regular ``n_sides``-gon with circumradius ``radius``; a first vertex at angle ``rotation``."""
    checks.integer("n_sides", n_sides, low=3, high=MAX_VERTICES)
    checks.positive("radius", radius)
    checks.number("rotation", rotation)
    cx, cy = _center(center)
    angles = rotation + 2 * math.pi * np.arange(int(n_sides)) / int(n_sides)
    return Polygon(np.column_stack([cx + radius * np.cos(angles), cy + radius * np.sin(angles)]))


def circle(radius: float = 100.0, resolution: int = 64, center: Sequence[float] = (0.0, 0.0)) -> Polygon:
    """A circular confinement (Li 2016) as a regular polygon with ``resolution`` sides."""
    checks.integer("resolution", resolution, low=3, high=MAX_VERTICES)
    return regular_polygon(resolution, radius, center)


def l_shape(size: float = 200.0, notch: float = 80.0, center: Sequence[float] = (0.0, 0.0)) -> Polygon:
    """A ``size`` x ``size`` square with its top-right ``notch`` x ``notch`` quarter removed (non-convex)."""
    checks.positive("size", size)
    checks.number("notch", notch, low=0.0, high=size, low_open=True, high_open=True)
    h = size / 2
    cx, cy = _center(center)
    pts = [(-h, -h), (h, -h), (h, h - notch), (h - notch, h - notch), (h - notch, h), (-h, h)]
    return Polygon([(cx + x, cy + y) for x, y in pts])


def star(n_points: int = 5, outer_radius: float = 110.0, inner_radius: float = 55.0,
         center: Sequence[float] = (0.0, 0.0)) -> Polygon:
    """A star with ``n_points`` tips at ``outer_radius`` and notches at ``inner_radius`` (non-convex)."""
    checks.integer("n_points", n_points, low=3, high=MAX_VERTICES // 2)
    checks.positive("outer_radius", outer_radius)
    checks.number("inner_radius", inner_radius, low=0.0, high=outer_radius, low_open=True, high_open=True)
    cx, cy = _center(center)
    k = np.arange(2 * int(n_points))
    radii = np.where(k % 2 == 0, outer_radius, inner_radius)
    angles = math.pi / 2 + math.pi * k / int(n_points)
    return Polygon(np.column_stack([cx + radii * np.cos(angles), cy + radii * np.sin(angles)]))


def from_vertices(vertices: Sequence[Sequence[float]]) -> Polygon:
    """A polygon from a plain list of ``[x, y]`` vertices (closing vertex optional; ints or floats)."""
    if isinstance(vertices, Sequence) and len(vertices) > MAX_VERTICES + 1:
        raise checks.ParameterError("vertices", f"<{len(vertices)} vertices>",
                                    f"at most {MAX_VERTICES} vertices (MAX_VERTICES: each edge costs every step)")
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
    if len(pts) > MAX_VERTICES:
        raise checks.ParameterError("vertices", f"<{len(pts)} vertices>",
                                    f"at most {MAX_VERTICES} vertices (MAX_VERTICES: each edge costs every step)")
    if len(np.unique(pts, axis=0)) < 3:
        raise ValueError(f"arena needs at least 3 distinct vertices, got {len(np.unique(pts, axis=0))}")
    poly = Polygon(pts)
    validate_polygon(poly)
    return poly


def from_file(path: str | Path) -> Polygon:
    """A polygon from a WKT file (``.wkt``/``.txt``) or a GeoJSON file (geometry, Feature or FeatureCollection).

    Every problem of the file (missing, a folder, not text, unreadable, not one hole-free polygon) is a
    :class:`cep.sim.checks.ParameterError` named ``path`` that names the file.
    """
    if not isinstance(path, (str, Path)) or not str(path):
        raise checks.ParameterError("path", path, "must be the path of a .wkt or .geojson file")
    path = Path(path)

    def refuse(problem: str):
        raise checks.ParameterError("path", str(path), problem)

    if not path.exists():
        refuse("arena file not found (no such file)")
    if path.is_dir():
        refuse("is a folder: give the .wkt or .geojson file inside it")
    if not path.is_file():
        refuse("is not a regular file")
    if path.stat().st_size > MAX_FILE_BYTES:
        refuse(f"is {path.stat().st_size} bytes: an arena file is at most {MAX_FILE_BYTES} bytes "
               f"(at most {MAX_VERTICES} vertices)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        refuse("is not a text file (utf-8): an arena file is WKT or GeoJSON text")
    except OSError as err:
        refuse(f"cannot be read: {err.strerror or err}")
    if path.suffix.lower() in (".json", ".geojson"):
        try:
            data = json.loads(text)
        except json.JSONDecodeError as err:
            refuse(f"is not valid GeoJSON: {err}")
        if not isinstance(data, dict):
            refuse(f"is not valid GeoJSON: the file holds a JSON {type(data).__name__}, not an object "
                   "(a Polygon geometry, a Feature or a FeatureCollection)")
        if data.get("type") == "FeatureCollection":
            features = data.get("features")
            if not isinstance(features, list) or len(features) != 1:
                refuse("a FeatureCollection must hold exactly one feature")
            data = features[0]
        if isinstance(data, dict) and data.get("type") == "Feature":
            data = data.get("geometry") or {}
        if not isinstance(data, dict):
            refuse(f"is not valid GeoJSON: a geometry must be an object, got a {type(data).__name__}")
        try:
            geom = shape(data)
        except Exception as err:  # shapely raises several types for malformed GeoJSON
            refuse(f"cannot read the GeoJSON geometry: {err}")
    else:
        try:
            geom = shapely.from_wkt(text.strip())
        except shapely.errors.GEOSException as err:
            refuse(f"is not valid WKT: {err}")
    if geom is None or geom.geom_type != "Polygon":
        refuse(f"must hold one Polygon, found a {getattr(geom, 'geom_type', 'nothing')}")
    if len(geom.interiors):
        refuse(f"the polygon has {len(geom.interiors)} hole(s): arenas with holes are not supported")
    try:
        return from_vertices(list(geom.exterior.coords))
    except ValueError as err:
        refuse(str(err))


def build_polygon(spec: str | Polygon | Sequence[Sequence[float]] | Mapping[str, Any]) -> Polygon:
    """Turn any arena description into a validated polygon.

    ``spec`` is a shapely ``Polygon``; a list of vertices; the name of a preset (``"rect200"``,
    ``"circle"``, ``"l_shape"``, ``"star"``); or a mapping ``{"kind": <one of ARENA_KINDS>, **params}``.
    """
    if isinstance(spec, Polygon):
        if len(spec.interiors):  # the env would silently lose the hole: refuse it, as a file with a hole is
            raise ValueError(f"arena polygon has {len(spec.interiors)} hole(s): arenas with holes are not supported")
        poly = from_vertices(list(spec.exterior.coords))
    elif isinstance(spec, shapely.Geometry):
        raise ValueError(f"arena must be a shapely Polygon, got a {spec.geom_type}")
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
    if np.abs(coords).max() > MAX_EXTENT:
        raise ValueError(f"arena coordinates must be within +-{MAX_EXTENT:g} m of the origin (MAX_EXTENT: float64 "
                         f"positions and the physics' parking place at 1e6 m), got {np.abs(coords).max():g} m")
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
    _regions: dict = field(default_factory=dict, repr=False, compare=False)  # clearance -> _region's answer

    def __post_init__(self):
        self._boundary = Boundary(self.edges)
        self._start_box = np.array(self.start.bounds, dtype=np.float64)  # x0, y0, x1, y1
        self._start_span = self._start_box[2:] - self._start_box[:2]

    @classmethod
    def build(cls, spec: Any, start_center: Sequence[float] = (0.0, 0.0), start_size: float = 20.0) -> "Arena":
        poly = build_polygon(spec)
        start_center = _center(start_center, "start_center")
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
        region, box_lo, box_span, sliver = self._region(clearance)
        if sliver:
            return _sample_in_triangles(rng, region, n)
        b = self._boundary
        out, count = np.empty((n, 2)), 0
        while count < n:  # rejection sampling, compiled; the acceptance rate is the area ratio
            u = rng.random((max(2 * (n - count), 16), 2))  # uniform_in_box's draws: the point is box_lo + box_span * u
            count = keep_clear_points(u, box_lo, box_span, b.a, b.e, b.inv_ee, clearance, self._start_box, out, count)
        return out

    def _region(self, clearance: float) -> tuple[Polygon, np.ndarray, np.ndarray, bool]:
        """Where pursuers may start, its bounding box (corner and size) and whether it is a sliver of that box;
        built and checked for room once per clearance."""
        found = self._regions.get(clearance)
        if found is None:
            region = self.polygon.buffer(-clearance).difference(self.start)
            if region.is_empty or region.area <= 0:
                raise ValueError(
                    f"no room for pursuers: the arena minus the start region, shrunk by {clearance} m, is empty")
            x0, y0, x1, y1 = region.bounds
            span = np.array((x1 - x0, y1 - y0))
            sliver = region.area < _MIN_ACCEPTANCE * float(np.prod(span))
            self._regions[clearance] = found = (region, np.array((x0, y0)), span, sliver)
        return found

    def sample_evader_position(self, rng: np.random.Generator) -> np.ndarray:
        return uniform_in_box(rng, self._start_box[:2], self._start_span, 2)


def uniform_in_box(rng: np.random.Generator, low: np.ndarray, span: np.ndarray, size) -> np.ndarray:
    """``rng.uniform(low, high, size)`` for ``span = high - low``: its very draws and arithmetic (low + span * u, u
    from ``rng.random``; tests/test_arena.py holds them equal), without the broadcasting of array bounds that costs a
    reset ~5 us a call."""
    return low + span * rng.random(size)


#: below this ratio of the pursuers' region to its bounding box (a thin sliver: pursuers nearly as wide as the
#: arena), rejection sampling would take millions of draws; the region is sampled through its triangles instead
_MIN_ACCEPTANCE = 0.01


def _sample_in_triangles(rng: np.random.Generator, region, n: int) -> np.ndarray:
    """``n`` points uniform in a polygonal ``region``: a triangle drawn by area, then a point uniform in it."""
    triangles = [t for t in shapely.get_parts(shapely.constrained_delaunay_triangles(region)) if t.area > 0]
    corners = np.array([np.asarray(t.exterior.coords)[:3] for t in triangles])  # (T, 3, 2)
    areas = np.array([t.area for t in triangles])
    pick = rng.choice(len(triangles), size=n, p=areas / areas.sum())
    u, v = rng.uniform(size=(2, n))
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    a, b, c = corners[pick, 0], corners[pick, 1], corners[pick, 2]
    return a + u[:, None] * (b - a) + v[:, None] * (c - a)

"""Scene files: TOML -> validated, frozen dataclasses, and back to TOML.

The format is the user contract described in docs/scene.md. Every problem is raised as a
`SceneError` that names the file, the TOML key path and what is wrong, so that the command line
can print one clear message (no traceback) and exit with status 2.
"""

from __future__ import annotations

import json
import math
import os
import re
import tomllib
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Iterable

import numpy as np
import shapely
import tomli_w

from pmm.geometry.narrow import narrowest_feature
from pmm.selectors import RELATIVE_TOLERANCE  # the selectors' "on the boundary"
from pmm.selectors import select_segments  # it needs this module's types for type checking only

Point = tuple[float, float]
Ring = tuple[Point, ...]


class SceneError(Exception):
    """Bad scene or command line: carries file, TOML key path and what is wrong."""

    def __init__(self, path: str, key: str, message: str):
        super().__init__(path, key, message)
        self.path = str(path)
        self.key = key
        self.message = message

    def __str__(self) -> str:
        if self.key:
            return f"{self.path}: {self.key}: {self.message}"
        return f"{self.path}: {self.message}"


# --------------------------------------------------------------------------------------------
# The resolved scene
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Mesh:
    size: float
    origin: Point = (0.0, 0.0)


@dataclass(frozen=True)
class Material:
    name: str
    young: float
    poisson: float
    unit_weight: float
    density: float | None
    tensile_strength: float | None
    fracture_toughness: float | None


@dataclass(frozen=True)
class Body:
    name: str
    material: str
    boundary: Ring
    holes: tuple[Ring, ...]


@dataclass(frozen=True)
class Crack:
    points: tuple[Point, ...]
    grow: bool
    water: bool
    pressure: float
    joints: Joints | None = None  # the crack's own joint law; None: the scene's [joints]


@dataclass(frozen=True)
class Water:
    level: float
    unit_weight: float
    start_level: float | None = None   # None: the water stands at ``level`` from the start
    increments: int = 1                 # equal rises from start_level up to level
    exit: str = "drained"               # a through crack's lower exit: "drained" / "standing"

    def levels(self) -> tuple[float, ...]:
        """The water levels of the run, rising: start_level, ..., level (one level without rain)."""
        if self.start_level is None or self.start_level == self.level:
            return (self.level,)
        step = (self.level - self.start_level) / self.increments
        return tuple(self.start_level + k * step for k in range(self.increments)) + (self.level,)


@dataclass(frozen=True)
class Selector:
    """A part of the bodies' boundaries: exactly one of side, segment, body is set."""

    side: str | None
    segment: tuple[Point, Point] | None
    body: str | None


@dataclass(frozen=True)
class Support:
    selector: Selector
    fix: str  # "x" | "y" | "xy"
    displacement: Point = (0.0, 0.0)  # m, the imposed value of the fixed components


@dataclass(frozen=True)
class Load:
    selector: Selector
    traction: Point | None
    pressure: float | None


@dataclass(frozen=True)
class Fracture:
    method: str
    r0: float | None  # None => 0.1 * half length of each crack, resolved per crack
    growth_length: float
    max_events: int


@dataclass(frozen=True)
class Joints:
    friction_angle: float
    cohesion: float
    tensile_strength: float


@dataclass(frozen=True)
class Interface:
    """The joint law between two named bodies (instead of [joints] there)."""

    bodies: tuple[str, str]
    joints: Joints


@dataclass(frozen=True)
class Contact:
    penalty: float  # 0 => automatic
    max_iterations: int


@dataclass(frozen=True)
class Analysis:
    static: bool
    dynamic: str  # "off" | "auto" | "on"


#: s: the default [dynamic] friction_lag (pmm.contact.motion: friction follows the normal
#: stress with this time constant)
FRICTION_LAG = 0.0
#: s: the default [dynamic] stiffness_damping (pmm.solvers.dissipation: C = b K)
STIFFNESS_DAMPING = 0.0


@dataclass(frozen=True)
class Dynamic:
    duration: float
    time_step: float
    beta: float
    gamma: float
    friction_lag: float = FRICTION_LAG
    stiffness_damping: float = STIFFNESS_DAMPING


@dataclass(frozen=True)
class Output:
    dir: str
    every: int
    checkpoint_every: int = 0    # dynamic steps between checkpoints (0: none; pmm.checkpoint)


@dataclass(frozen=True)
class Probe:
    name: str
    point: Point


@dataclass(frozen=True)
class Scene:
    """A validated scene with every default filled in.

    `path` records where it came from and takes no part in equality, so a scene written by
    `scene_to_toml` and read back compares equal to the original.
    """

    path: str = field(compare=False)
    name: str
    plane: str
    gravity: float
    mesh: Mesh
    materials: dict[str, Material]
    bodies: tuple[Body, ...]
    cracks: tuple[Crack, ...]
    water: Water | None
    supports: tuple[Support, ...]
    loads: tuple[Load, ...]
    fracture: Fracture | None
    joints: Joints | None
    contact: Contact | None
    analysis: Analysis
    dynamic: Dynamic | None
    output: Output
    solver: dict[str, str]
    probes: tuple[Probe, ...]
    interfaces: tuple[Interface, ...] = ()   # joint laws between named bodies

    __hash__ = None  # type: ignore[assignment]  # holds dicts


# --------------------------------------------------------------------------------------------
# Keys and defaults
# --------------------------------------------------------------------------------------------

SECTIONS = (
    "scene", "mesh", "material", "materials", "domain", "bodies", "cracks", "water",
    "supports", "loads", "fracture", "joints", "contact", "analysis", "dynamic", "output",
    "solver", "probes", "run",
    "interfaces",
)
_KEYS = {
    "scene": ("name", "plane", "gravity"),
    "mesh": ("size", "origin"),
    "material": ("young", "poisson", "unit_weight", "density", "tensile_strength",
                 "fracture_toughness"),
    "domain": ("boundary", "holes", "material"),
    "bodies": ("name", "material", "boundary", "holes"),
    "cracks": ("points", "grow", "water", "pressure", "joints"),
    "water": ("level", "unit_weight", "start_level", "increments", "exit"),
    "supports": ("side", "segment", "body", "fix", "displacement"),
    "loads": ("side", "segment", "body", "traction", "pressure"),
    "fracture": ("method", "r0", "growth_length", "max_events"),
    "joints": ("friction_angle", "cohesion", "tensile_strength"),
    "interfaces": ("bodies", "friction_angle", "cohesion", "tensile_strength"),
    "contact": ("penalty", "max_iterations"),
    "analysis": ("static", "dynamic"),
    "dynamic": ("duration", "time_step", "beta", "gamma", "friction_lag",
                "stiffness_damping"),
    "output": ("dir", "every", "checkpoint_every"),
    "probes": ("name", "point"),
    "run": ("out", "petsc_options", "r0", "penalty", "ranks", "pmm", "petsc", "numpy"),
}
PLANES = ("strain", "stress")
SIDES = ("left", "right", "bottom", "top")
FIXES = ("x", "y", "xy")
FRACTURE_METHODS = ("sampled_stress", "interaction_integral")
DYNAMIC_MODES = ("off", "auto", "on")
SELECTOR_KEYS = ("side", "segment", "body")
DEFAULT_MATERIAL = "default"
DOMAIN_BODY = "domain"

#: the largest coordinate accepted, m: far beyond any slope, far below where areas and grid
#: indices overflow
COORDINATE_LIMIT = 1.0e9
#: the largest magnitude of any number: beyond it, squares and norms overflow
NUMBER_LIMIT = 1.0e100
#: features of a body narrower than this fraction of mesh.size are refused (see pmm.geometry.narrow)
MIN_FEATURE = 1.0e-4
#: the largest mesh.size accepted, in extents of the bodies (the diagonal of their bounding box):
#: one triangle holds the whole scene long before it; from about 1e5 on, round-off hides the
#: supports from the test for free motions (a confined column at h = 1e6 x its extent is
#: reported free to rotate, at 1e7 it settles 17% short)
MAX_SIZE_PER_EXTENT = 1.0e3

#: the longest scene.name: the longest output file name it makes stays below the 255 bytes
#: of a file name
MAX_NAME = 200
#: the most time steps of a dynamic stage (duration / time_step): beyond, the run would not end
MAX_DYNAMIC_STEPS = 1.0e8
#: the most water increments: each one is a static stage
MAX_WATER_INCREMENTS = 10_000
_NAME_RE = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.\-]*")
_OPTION_RE = re.compile(r"[A-Za-z0-9_]+")
_REQUIRED: Any = object()


# --------------------------------------------------------------------------------------------
# Typed values with key paths
# --------------------------------------------------------------------------------------------


def _describe(value: Any) -> str:
    """A short rendering of a TOML value for error messages."""
    if isinstance(value, bool):
        return "true (a boolean)" if value else "false (a boolean)"
    if isinstance(value, (int, float)):
        return str(value)
    if isinstance(value, str):
        return json.dumps(value) + " (a string)"
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        try:
            text = json.dumps(value)
        except (TypeError, ValueError):
            text = ""
        return text if text and len(text) <= 60 else f"an array of {len(value)} items"
    return f"{value} (a {type(value).__name__})"


def _is_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _bounds(gt: float | None, ge: float | None, lt: float | None) -> str:
    parts = [f"{op} {bound:g}" for op, bound in ((">", gt), (">=", ge), ("<", lt)) if bound is not None]
    return (" " + " and ".join(parts)) if parts else ""


def _number(file: str, key: str, value: Any, gt: float | None = None,
            ge: float | None = None, lt: float | None = None) -> float:
    """A finite float within the bounds; ints are accepted, booleans are not."""
    ok = _is_number(value) and math.isfinite(value)
    if ok and abs(value) > NUMBER_LIMIT:
        raise SceneError(file, key, f"{value:g} is beyond +-{NUMBER_LIMIT:g} (its squares and the "
                                    "norms of the solution would overflow)")
    if ok:
        x = float(value)
        ok = (gt is None or x > gt) and (ge is None or x >= ge) and (lt is None or x < lt)
    if not ok:
        raise SceneError(file, key, f"must be a number{_bounds(gt, ge, lt)}, got {_describe(value)}")
    return float(value)


def _integer(file: str, key: str, value: Any, ge: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < ge:
        raise SceneError(file, key, f"must be an integer >= {ge}, got {_describe(value)}")
    return value


def _boolean(file: str, key: str, value: Any) -> bool:
    if not isinstance(value, bool):
        raise SceneError(file, key, f"must be true or false, got {_describe(value)}")
    return value


def _string(file: str, key: str, value: Any, choices: Iterable[str] | None = None) -> str:
    if choices is not None:
        choices = tuple(choices)
        if value not in choices or not isinstance(value, str):
            expected = ", ".join(json.dumps(c) for c in choices)
            raise SceneError(file, key, f"must be one of {expected}, got {_describe(value)}")
    elif not isinstance(value, str) or not value:
        raise SceneError(file, key, f"must be a non-empty string, got {_describe(value)}")
    return value


def _two_numbers(file: str, key: str, value: Any) -> Point:
    if not (isinstance(value, list) and len(value) == 2
            and all(_is_number(v) and math.isfinite(v) for v in value)):
        raise SceneError(file, key, f"must be a point [x, y] of two numbers, got {_describe(value)}")
    return (float(value[0]), float(value[1]))


def _point(file: str, key: str, value: Any) -> Point:
    value = _two_numbers(file, key, value)
    if max(abs(value[0]), abs(value[1])) > NUMBER_LIMIT:
        raise SceneError(file, key, f"{max(value, key=abs):g} is beyond +-{NUMBER_LIMIT:g} (its "
                                    "squares and the norms of the solution would overflow)")
    return (float(value[0]), float(value[1]))


def _position(file: str, key: str, value: Any) -> Point:
    """A point of the geometry: within COORDINATE_LIMIT of the origin."""
    p = _two_numbers(file, key, value)
    if max(abs(p[0]), abs(p[1])) > COORDINATE_LIMIT:
        raise SceneError(file, key, f"the coordinate {max(p, key=abs):g} is beyond +-{COORDINATE_LIMIT:g} m "
                                    "(areas and grid indices would overflow); shift the geometry")
    return p


def _points(file: str, key: str, value: Any) -> tuple[Point, ...]:
    if not isinstance(value, list):
        raise SceneError(file, key, f"must be an array of points [[x, y], ...], got {_describe(value)}")
    return tuple(_position(file, f"{key}[{j}]", p) for j, p in enumerate(value))


class _Table:
    """One TOML table being read: typed getters that know their key path, unknown-key check."""

    def __init__(self, file: str, key: str, data: Any, allowed: Iterable[str] | None):
        if not isinstance(data, dict):
            raise SceneError(file, key or "", f"must be a table, got {_describe(data)}")
        self.file, self.key, self.data = file, key, data
        if allowed is not None:
            allowed = tuple(allowed)
            for name in data:
                if name not in allowed:
                    raise self.error(name, f"unknown key (expected one of: {', '.join(allowed)})")

    def path(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def error(self, name: str, message: str) -> SceneError:
        return SceneError(self.file, self.path(name), message)

    def has(self, name: str) -> bool:
        return name in self.data

    def read(self, name: str, default: Any, read: Callable[[str, str, Any], Any]) -> Any:
        """The value of `name` checked by `read(file, key, value)`, or the default."""
        if name not in self.data:
            if default is _REQUIRED:
                raise self.error(name, "required key is missing")
            return default
        return read(self.file, self.path(name), self.data[name])

    def number(self, name: str, default: Any = _REQUIRED, **bounds: float) -> Any:
        return self.read(name, default, lambda f, k, v: _number(f, k, v, **bounds))

    def integer(self, name: str, default: Any = _REQUIRED, ge: int = 0) -> Any:
        return self.read(name, default, lambda f, k, v: _integer(f, k, v, ge))

    def boolean(self, name: str, default: Any = _REQUIRED) -> Any:
        return self.read(name, default, _boolean)

    def string(self, name: str, default: Any = _REQUIRED, choices: Iterable[str] | None = None) -> Any:
        return self.read(name, default, lambda f, k, v: _string(f, k, v, choices))

    def point(self, name: str, default: Any = _REQUIRED) -> Any:
        return self.read(name, default, _point)

    def table(self, name: str, allowed: Iterable[str] | None, required: bool = False) -> _Table | None:
        if name not in self.data:
            if required:
                raise self.error(name, f"required section [{self.path(name)}] is missing")
            return None
        return _Table(self.file, self.path(name), self.data[name], allowed)

    def section(self, name: str, allowed: Iterable[str]) -> _Table:
        """A sub-table, empty when left out, so that every key takes its default."""
        return self.table(name, allowed) or _Table(self.file, self.path(name), {}, None)

    def array_of_tables(self, name: str, allowed: Iterable[str]) -> list[_Table]:
        value = self.data.get(name, [])
        if not isinstance(value, list):
            raise self.error(name, f"must be an array of tables ([[{name}]]), got {_describe(value)}")
        return [_Table(self.file, f"{self.path(name)}[{i}]", item, allowed)
                for i, item in enumerate(value)]


# --------------------------------------------------------------------------------------------
# Geometry checks
# --------------------------------------------------------------------------------------------


def _drop_repeats(points: tuple[Point, ...], closed: bool) -> tuple[Point, ...]:
    """Drop consecutive repeated points (and a ring's repeated closing point)."""
    kept = [p for i, p in enumerate(points) if i == 0 or p != points[i - 1]]
    if closed and len(kept) > 1 and kept[-1] == kept[0]:
        kept.pop()
    return tuple(kept)


def _where(reason: str) -> str:
    """'Self-intersection[0.5 0.5]' -> ' near (0.5, 0.5)'."""
    m = re.search(r"\[([-+0-9.eE]+) ([-+0-9.eE]+)", reason)
    return f" near ({m.group(1)}, {m.group(2)})" if m else f" ({reason})"


def _ring(file: str, key: str, value: Any) -> Ring:
    """A simple closed polygon ring of at least 3 distinct points with positive area."""
    points = _drop_repeats(_points(file, key, value), closed=True)
    if len(set(points)) < 3:
        raise SceneError(file, key, f"a ring needs at least 3 distinct points, got {len(set(points))}")
    polygon = shapely.Polygon(points)
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    scale2 = (max(xs) - min(xs)) ** 2 + (max(ys) - min(ys)) ** 2
    if shapely.convex_hull(polygon).area <= 1e-12 * scale2:
        raise SceneError(file, key, "degenerate ring: its points are collinear, so it has zero area")
    if not shapely.is_valid(polygon):
        where = _where(shapely.is_valid_reason(polygon))
        raise SceneError(file, key, f"the ring intersects itself{where}; it must be a simple polygon")
    return points


def _holes(file: str, key: str, value: Any, shell: Ring) -> tuple[Ring, ...]:
    """Inner rings, each inside the outer ring and not overlapping each other."""
    if not isinstance(value, list):
        raise SceneError(file, key, f"must be an array of rings [[[x, y], ...], ...], got {_describe(value)}")
    outer = shapely.Polygon(shell)
    holes: list[Ring] = []
    for k, item in enumerate(value):
        ring = _ring(file, f"{key}[{k}]", item)
        inner = shapely.Polygon(ring)
        if not outer.covers(inner):
            raise SceneError(file, f"{key}[{k}]", "the hole is not inside the boundary")
        for j, other in enumerate(holes):
            if shapely.relate_pattern(inner, shapely.Polygon(other), "T********"):
                raise SceneError(file, f"{key}[{k}]", f"the hole overlaps {key.rsplit('.', 1)[-1]}[{j}]")
        holes.append(ring)
    polygon = shapely.Polygon(shell, holes)
    if not shapely.is_valid(polygon):
        where = _where(shapely.is_valid_reason(polygon))
        raise SceneError(file, key, f"the holes make the body invalid{where} "
                                    "(a hole may touch the boundary or another hole at points only)")
    return tuple(holes)


def body_polygon(body: Body) -> shapely.Polygon:
    """The closed region of a body as a shapely polygon."""
    return shapely.Polygon(body.boundary, body.holes)


def _check_bodies_disjoint(file: str, keys: list[str], bodies: tuple[Body, ...]) -> None:
    """Bodies may touch but not overlap. Only the pairs whose regions meet are measured (a
    tree query), so an assembly of many blocks costs about as much as their number."""
    polygons = np.array([body_polygon(b) for b in bodies], dtype=object)
    if len(polygons) < 2:
        return
    first, second = shapely.STRtree(polygons).query(polygons, predicate="intersects")
    i, j = first[first < second], second[first < second]
    shared = shapely.area(shapely.intersection(polygons[i], polygons[j]))
    area = shapely.area(polygons)
    bad = np.flatnonzero(shared > 1e-9 * np.minimum(area[i], area[j]))
    if len(bad) == 0:
        return
    k = bad[np.lexsort((i[bad], j[bad]))[0]]          # the first j, then the first i
    a, b = int(i[k]), int(j[k])
    raise SceneError(file, f"{keys[b]}.boundary",
                     f"overlaps body {json.dumps(bodies[a].name)} ({keys[a]}) over an area "
                     f"of {shared[k]:g} m^2; bodies may touch but not overlap")


# --------------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------------


def _read_head(doc: _Table) -> tuple[str, str, float]:
    t = doc.table("scene", _KEYS["scene"], required=True)
    name = t.string("name")
    if not _NAME_RE.fullmatch(name):
        raise t.error("name", "must start with a letter or digit and use only letters, digits, "
                              f"'_', '-', '.' (it names the output files), got {_describe(name)}")
    if len(name) > MAX_NAME:
        raise t.error("name", f"{len(name)} characters is longer than {MAX_NAME}: it names the "
                              "output files (NAME_cracks_NNNNNN_rRRRR.vtu), and a file name "
                              "holds at most 255")
    return name, t.string("plane", "strain", PLANES), t.number("gravity", 9.81, ge=0.0)


def _read_mesh(doc: _Table) -> Mesh:
    t = doc.table("mesh", _KEYS["mesh"], required=True)
    size = t.number("size", gt=0.0)
    if size > COORDINATE_LIMIT:
        raise t.error("size", f"{size:g} m is beyond {COORDINATE_LIMIT:g} m (the grid's nodes and "
                              "areas would overflow)")
    return Mesh(size=size, origin=t.read("origin", (0.0, 0.0), _position))


def _check_mesh_size(file: str, mesh: Mesh, polygons: list[shapely.Polygon]) -> None:
    """A mesh.size beyond MAX_SIZE_PER_EXTENT extents of the bodies is a mistake (of units,
    most likely): refused, since round-off would decide what the supports hold."""
    x0, y0, x1, y1 = shapely.total_bounds(polygons)
    extent = math.hypot(x1 - x0, y1 - y0)
    if mesh.size > MAX_SIZE_PER_EXTENT * extent:
        raise SceneError(file, "mesh.size", f"{mesh.size:g} m is more than "
                         f"{MAX_SIZE_PER_EXTENT:g} x the extent of the bodies ({extent:.4g} m, "
                         "the diagonal of their bounding box): one triangle holds them all "
                         "and round-off decides what the supports hold (a mistake of units?)")


def _read_analysis(doc: _Table) -> Analysis:
    t = doc.section("analysis", _KEYS["analysis"])
    return Analysis(static=t.boolean("static", True), dynamic=t.string("dynamic", "auto", DYNAMIC_MODES))


def _read_material(t: _Table, name: str, needs_density: bool) -> Material:
    material = Material(
        name=name,
        young=t.number("young", gt=0.0),
        poisson=t.number("poisson", ge=0.0, lt=0.5),
        unit_weight=t.number("unit_weight", 0.0, ge=0.0),
        density=t.number("density", None, gt=0.0),
        tensile_strength=t.number("tensile_strength", None, ge=0.0),
        fracture_toughness=t.number("fracture_toughness", None, ge=0.0),
    )
    if needs_density and material.density is None:
        raise t.error("density", 'required when gravity = 0 and analysis.dynamic = "on" '
                                 "(the mass cannot come from unit_weight / gravity)")
    return material


def _read_materials(doc: _Table, needs_density: bool) -> dict[str, Material]:
    """[material] -> one material named "default"; [materials.NAME] -> one per table."""
    if doc.has("material") and doc.has("materials"):
        raise doc.error("materials", "give either [material] (one material) or "
                                     "[materials.NAME] tables (several), not both")
    if doc.has("material"):
        t = doc.table("material", _KEYS["material"])
        return {DEFAULT_MATERIAL: _read_material(t, DEFAULT_MATERIAL, needs_density)}
    group = doc.table("materials", None)
    if group is None:
        raise doc.error("material", "required: a [material] table or [materials.NAME] tables")
    if not group.data:
        raise doc.error("materials", "needs at least one [materials.NAME] table")
    materials = {}
    for name in group.data:
        if not name.strip():
            raise group.error(name, "a material name must not be empty")
        t = group.table(name, _KEYS["material"])
        materials[name] = _read_material(t, name, needs_density)
    return materials


def _body_material(t: _Table, materials: dict[str, Material]) -> str:
    """The body's material key; it may be left out when the scene has a single material."""
    if not t.has("material"):
        if len(materials) == 1:
            return next(iter(materials))
        names = ", ".join(materials)
        raise t.error("material", f"required when there are several materials (one of: {names})")
    return t.string("material", choices=materials)


def _read_body(t: _Table, name: str, materials: dict[str, Material], mesh: Mesh) -> Body:
    material = _body_material(t, materials)
    boundary = t.read("boundary", _REQUIRED, _ring)
    holes = _holes(t.file, t.path("holes"), t.data.get("holes", []), boundary)
    _check_narrow(t, boundary, holes, mesh)
    return Body(name=name, material=material, boundary=boundary, holes=holes)


def _check_narrow(t: _Table, boundary: Ring, holes: tuple[Ring, ...], mesh: Mesh) -> None:
    """Refuse needles, slits, thin walls and necks narrower than MIN_FEATURE * mesh.size."""
    width = MIN_FEATURE * mesh.size
    found = narrowest_feature([boundary, *holes], width)
    if found is None:
        return
    key = t.path("boundary") if found.ring == 0 else t.path(f"holes[{found.ring - 1}]")
    other = "its boundary" if found.other_ring == 0 else f"holes[{found.other_ring - 1}]"
    raise SceneError(t.file, key, f"a feature {found.width:.3g} m wide near "
                                  f"({found.point[0]:g}, {found.point[1]:g}) (the vertex is that close "
                                  f"to an edge of {other}): narrower than {MIN_FEATURE:g} x mesh.size = "
                                  f"{width:.3g} m, which the mesh cannot resolve; widen it or model "
                                  "a slit as a crack")


def _read_bodies(doc: _Table, materials: dict[str, Material],
                 mesh: Mesh) -> tuple[tuple[Body, ...], list[str]]:
    """[domain] -> one body named "domain"; [[bodies]] -> several. Also returns their key paths."""
    if doc.has("domain") and doc.has("bodies"):
        raise doc.error("bodies", "give either [domain] (one body) or [[bodies]] (several), not both")
    if doc.has("domain"):
        t = doc.table("domain", _KEYS["domain"])
        return (_read_body(t, DOMAIN_BODY, materials, mesh),), ["domain"]
    if not doc.has("bodies"):
        raise doc.error("domain", "required: a [domain] table or [[bodies]] tables")
    tables = doc.array_of_tables("bodies", _KEYS["bodies"])
    if not tables:
        raise doc.error("bodies", "needs at least one [[bodies]] table")
    bodies: list[Body] = []
    for i, t in enumerate(tables):
        name = t.string("name", f"body{i}")
        for j, other in enumerate(bodies):
            if other.name == name:
                raise t.error("name", f"duplicate body name {json.dumps(name)} (also bodies[{j}])")
        bodies.append(_read_body(t, name, materials, mesh))
    keys = [t.key for t in tables]
    _check_bodies_disjoint(doc.file, keys, tuple(bodies))
    return tuple(bodies), keys


def _read_water(doc: _Table) -> Water | None:
    t = doc.table("water", _KEYS["water"])
    if t is None:
        return None
    level = t.number("level")
    start = t.number("start_level", None)
    if start is not None and start > level:
        raise t.error("start_level", f"must not be above level = {level:g} (the water rises)")
    increments = t.integer("increments", 1, ge=1)
    if increments > MAX_WATER_INCREMENTS:
        raise t.error("increments", f"{increments} is more than {MAX_WATER_INCREMENTS}: each "
                      "increment is a static stage (solves, tips, growth) of its own")
    if t.has("increments") and start is None:
        raise t.error("increments", "needs start_level (the level the water rises from)")
    return Water(level=level, unit_weight=t.number("unit_weight", 9810.0, ge=0.0),
                 start_level=start, increments=increments,
                 exit=t.string("exit", "drained", ("drained", "standing")))


def _read_crack(t: _Table, has_water: bool, polygons: list[shapely.Polygon]) -> Crack:
    key = t.path("points")
    points = t.read("points", _REQUIRED, _points)
    if len(points) < 2:
        raise t.error("points", f"a crack needs at least 2 points, got {len(points)}")
    for j in range(1, len(points)):
        if points[j] == points[j - 1]:
            raise t.error("points", f"points {j - 1} and {j} coincide: a zero-length segment")
    line = shapely.LineString(points)
    if not any(shapely.relate_pattern(line, p, "T********") for p in polygons):
        raise SceneError(t.file, key, "the crack lies outside every body (it must cross a body's interior)")
    water = t.boolean("water", has_water)
    if water and not has_water:
        raise t.error("water", "water = true needs a [water] section (its level and unit weight)")
    return Crack(points=points, grow=t.boolean("grow", True), water=water,
                 pressure=t.number("pressure", 0.0))


def _check_crack_overlaps(file: str, cracks: tuple[Crack, ...], tol: float) -> None:
    """Cracks may cross or meet, but not run along each other (or fold back on themselves):
    the faces there would be doubled, with two pressures and two sets of contact springs. The
    pairs compared are those whose lines meet (a tree query), so a jointed mass of many cracks
    costs about as much as their number."""
    lines = [shapely.LineString(c.points) for c in cracks]
    for j, line in enumerate(lines):
        pts = cracks[j].points
        drawn = sum(math.dist(a, b) for a, b in zip(pts, pts[1:]))
        folded = drawn - shapely.unary_union(line).length
        if folded > tol:
            raise SceneError(file, f"cracks[{j}].points", f"the crack runs back along itself "
                             f"for {folded:.4g} m; a crack may not overlap itself")
    if len(lines) < 2:
        return
    geoms = np.array(lines, dtype=object)
    first, second = shapely.STRtree(geoms).query(geoms, predicate="intersects")
    i, j = first[first < second], second[first < second]
    common = shapely.intersection(geoms[i], geoms[j])
    overlap = np.flatnonzero(shapely.length(common) > tol)
    if len(overlap) == 0:
        return
    k = overlap[np.lexsort((i[overlap], j[overlap]))[0]]      # the first j, then the first i
    x, y = shapely.get_coordinates(common[k].representative_point())[0]
    raise SceneError(file, f"cracks[{j[k]}].points", f"the crack runs along cracks[{i[k]}] "
                     f"for {shapely.length(common[k]):.4g} m near ({x:.6g}, {y:.6g}); cracks may "
                     "cross or meet but not overlap: merge them into one")


def _read_selector(t: _Table, bodies: tuple[Body, ...]) -> Selector:
    given = [k for k in SELECTOR_KEYS if t.has(k)]
    if len(given) != 1:
        got = " and ".join(given) if given else "none"
        raise SceneError(t.file, t.key, f"needs exactly one of side, segment, body; got {got}")
    side = t.string("side", None, SIDES)
    body = t.string("body", None, [b.name for b in bodies])
    segment = None
    if t.has("segment"):
        ends = t.read("segment", _REQUIRED, _points)
        if len(ends) != 2 or ends[0] == ends[1]:
            raise t.error("segment", "must be two distinct end points [[x0, y0], [x1, y1]]")
        segment = (ends[0], ends[1])
    return Selector(side=side, segment=segment, body=body)


def _read_support(t: _Table, bodies: tuple[Body, ...]) -> Support:
    selector = _read_selector(t, bodies)
    fix = t.string("fix", "xy", FIXES)
    displacement = tuple(float(v) for v in t.point("displacement", (0.0, 0.0)))
    for axis, value in zip("xy", displacement):
        if value != 0.0 and axis not in fix:
            raise t.error("displacement", f"the {axis} component is {value:g} m but fix = "
                          f"\"{fix}\" leaves {axis} free: a free component takes no value (use 0)")
    return Support(selector=selector, fix=fix, displacement=displacement)


def _read_load(t: _Table, bodies: tuple[Body, ...]) -> Load:
    selector = _read_selector(t, bodies)
    if t.has("traction") == t.has("pressure"):
        what = "both" if t.has("traction") else "neither"
        raise SceneError(t.file, t.key, f"needs traction = [tx, ty] or pressure = p, got {what}")
    return Load(selector=selector, traction=t.point("traction", None), pressure=t.number("pressure", None))


def _read_fracture(doc: _Table, mesh: Mesh) -> Fracture | None:
    t = doc.table("fracture", _KEYS["fracture"])
    if t is None:
        return None
    growth_length = t.number("growth_length", 3.0 * mesh.size, gt=0.0)
    if growth_length < MIN_FEATURE * mesh.size:
        raise t.error("growth_length", f"{growth_length:g} m is shorter than {MIN_FEATURE:g} x "
                      f"mesh.size = {MIN_FEATURE * mesh.size:g} m, which the mesh cannot resolve "
                      "(the crack would not grow)")
    r0 = t.number("r0", None, gt=0.0)
    if r0 is not None and r0 < MIN_FEATURE * mesh.size:
        raise t.error("r0", f"{r0:g} m is shorter than {MIN_FEATURE:g} x mesh.size = "
                      f"{MIN_FEATURE * mesh.size:g} m: the samples round onto the tip (r0 = "
                      "1e-300 gave sigma_theta NaN and a tip that never grows)")
    return Fracture(
        method=t.string("method", "sampled_stress", FRACTURE_METHODS),
        r0=r0,
        growth_length=growth_length,
        max_events=t.integer("max_events", 50, ge=0),
    )


def _check_r0(file: str, fracture: Fracture | None, cracks: tuple[Crack, ...],
              bodies: tuple[Body, ...], polygons: list[shapely.Polygon]) -> None:
    """r0 is where sigma_theta is taken, a distance from a tip: at or beyond the farthest
    boundary point of the bodies a crack crosses (seen from either end of it) every sample lies
    outside them, and sigma_theta is nothing the body carries."""
    if fracture is None or fracture.r0 is None:
        return
    for j, crack in enumerate(cracks):
        line = shapely.LineString(crack.points)
        ends = (crack.points[0], crack.points[-1])
        reach, name = max((float(np.max(np.hypot(*(np.asarray(poly.exterior.coords)[:, None]
                                                    - np.asarray(ends)[None]).T))), body.name)
                          for body, poly in zip(bodies, polygons) if line.intersects(poly))
        if fracture.r0 >= reach:
            raise SceneError(file, "fracture.r0",
                             f"{fracture.r0:g} m is larger than body '{name}' around "
                             f"cracks[{j}]: its farthest boundary point is {reach:.4g} m from "
                             "the crack's ends, so sigma_theta would be taken outside the body; "
                             "r0 must be smaller")


def _read_law(t: _Table, default: Joints) -> Joints:
    """A Mohr-Coulomb joint law: the keys of [joints], each defaulting to ``default``'s."""
    return Joints(
        friction_angle=t.number("friction_angle", default.friction_angle, ge=0.0, lt=90.0),
        cohesion=t.number("cohesion", default.cohesion, ge=0.0),
        tensile_strength=t.number("tensile_strength", default.tensile_strength, ge=0.0),
    )


def _read_joints(doc: _Table) -> Joints:
    return _read_law(doc.section("joints", _KEYS["joints"]), Joints(0.0, 0.0, 0.0))


def _read_crack_joints(doc: _Table, cracks: tuple[Crack, ...],
                       joints: Joints) -> tuple[Crack, ...]:
    """Each crack with its own `joints` table (its keys default to [joints]'s) carries it."""
    tables = doc.array_of_tables("cracks", _KEYS["cracks"])
    return tuple(replace(c, joints=_read_law(t.table("joints", _KEYS["joints"]), joints))
                 if t.has("joints") else c for c, t in zip(cracks, tables))


def _body_pair(names: list[str]) -> Callable[[str, str, Any], tuple[str, str]]:
    def read(file: str, key: str, value: Any) -> tuple[str, str]:
        if (not isinstance(value, list) or len(value) != 2
                or not all(isinstance(v, str) for v in value)):
            raise SceneError(file, key,
                             f'must be two body names ["a", "b"], got {_describe(value)}')
        for v in value:
            if v not in names:
                raise SceneError(file, key, f"unknown body {json.dumps(v)} (the bodies are: "
                                 f"{', '.join(names)})")
        if value[0] == value[1]:
            raise SceneError(file, key, f"the two bodies must differ, got {json.dumps(value[0])} "
                             "twice (a body's own cracks take [[cracks]] joints)")
        return (value[0], value[1])
    return read


def _read_interfaces(doc: _Table, bodies: tuple[Body, ...],
                     joints: Joints) -> tuple[Interface, ...]:
    """[[interfaces]]: the joint law between two named bodies, each pair once."""
    tables = doc.array_of_tables("interfaces", _KEYS["interfaces"])
    if tables and len(bodies) < 2:
        raise doc.error("interfaces", "an interface lies between two bodies ([[bodies]]), and "
                        "the scene has one")
    names = [b.name for b in bodies]
    found: list[Interface] = []
    for i, t in enumerate(tables):
        pair = t.read("bodies", _REQUIRED, _body_pair(names))
        for j, other in enumerate(found):
            if set(other.bodies) == set(pair):
                raise t.error("bodies", f"duplicate pair {json.dumps(list(pair))} (also "
                              f"interfaces[{j}])")
        found.append(Interface(bodies=pair, joints=_read_law(t, joints)))
    return tuple(found)


def crack_joints(scene: Scene, crack: int) -> Joints | None:
    """The joint law of crack ``crack``'s faces: its own, else the scene's [joints]."""
    own = scene.cracks[crack].joints if 0 <= crack < len(scene.cracks) else None
    return own if own is not None else scene.joints


def _read_contact(doc: _Table) -> Contact:
    t = doc.section("contact", _KEYS["contact"])
    return Contact(penalty=t.number("penalty", 0.0, ge=0.0),
                   max_iterations=t.integer("max_iterations", 30, ge=1))


def _read_dynamic(doc: _Table) -> Dynamic:
    t = doc.section("dynamic", _KEYS["dynamic"])
    dynamic = Dynamic(
        duration=t.number("duration", 2.0, gt=0.0),
        time_step=t.number("time_step", 1.0e-3, gt=0.0),
        beta=t.number("beta", 0.25, gt=0.0),
        gamma=t.number("gamma", 0.5, gt=0.0),
        friction_lag=t.number("friction_lag", FRICTION_LAG, ge=0.0),
        stiffness_damping=t.number("stiffness_damping", STIFFNESS_DAMPING, ge=0.0),
    )
    steps = dynamic.duration / dynamic.time_step
    if steps > MAX_DYNAMIC_STEPS:
        raise t.error("time_step", f"{dynamic.time_step:g} s makes {steps:.3g} steps of "
                      f"duration = {dynamic.duration:g} s, more than {MAX_DYNAMIC_STEPS:g} "
                      "(the run would not end); use a larger time_step or a shorter duration")
    if dynamic.gamma < 0.5:
        raise t.error("gamma", f"{dynamic.gamma:g} is below 1/2: Newmark then amplifies every "
                      "motion whatever the time step (negative numerical damping)")
    if dynamic.beta < dynamic.gamma / 2:
        raise t.error("beta", f"{dynamic.beta:g} is below gamma / 2 = {dynamic.gamma / 2:g}: "
                      "Newmark is then only conditionally stable and pmm does not check the "
                      "step against the stability limit (beta = 1e-6 with time_step = 0.01 "
                      "grew a box's energy 2000 times and completed); use beta >= gamma / 2")
    return dynamic


def _read_output(doc: _Table, name: str, analysis: Analysis | None = None) -> Output:
    t = doc.section("output", _KEYS["output"])
    checkpoint_every = t.integer("checkpoint_every", 0, ge=0)
    if checkpoint_every and analysis is not None and analysis.dynamic == "off":
        raise t.error("checkpoint_every", 'checkpoints are written in the dynamic stage only, '
                      'and analysis.dynamic = "off" (a static run is restarted by running it '
                      'again; leave the key out or set it to 0)')
    return Output(dir=t.string("dir", f"out/{name}"), every=t.integer("every", 1, ge=1),
                  checkpoint_every=checkpoint_every)


def _option_value(value: Any) -> str | None:
    """A PETSc option value as PETSc reads it: true -> "true", 1e-8 -> "1e-08"."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (str, int, float)):
        return str(value)
    return None


def _read_solver(doc: _Table) -> dict[str, str]:
    t = doc.table("solver", None)
    if t is None:
        return {}
    options = {}
    for name, value in t.data.items():
        if name.startswith("-"):
            raise t.error(name, "write PETSc options without the leading dash")
        if not _OPTION_RE.fullmatch(name):
            raise t.error(name, "a PETSc option name uses only letters, digits and '_'")
        text = _option_value(value)
        if text is None:
            raise t.error(name, f"must be a string, number or boolean, got {_describe(value)}")
        options[name] = text
    return options


def _read_probes(doc: _Table, polygons: list[shapely.Polygon]) -> tuple[Probe, ...]:
    probes: list[Probe] = []
    # "on the boundary" as the selectors take it: a point given to round-off, e.g. a vertex of an
    # arc computed in another order, is on it
    x0, y0, x1, y1 = shapely.total_bounds(polygons)
    tol = RELATIVE_TOLERANCE * float(np.hypot(x1 - x0, y1 - y0))
    for t in doc.array_of_tables("probes", _KEYS["probes"]):
        name = t.string("name")
        for j, other in enumerate(probes):
            if other.name == name:
                raise t.error("name", f"duplicate probe name {json.dumps(name)} (also probes[{j}])")
        point = t.read("point", _REQUIRED, _position)
        if not any(p.distance(shapely.Point(point)) <= tol for p in polygons):
            raise t.error("point", f"the point {list(point)} lies outside every body")
        probes.append(Probe(name=name, point=point))
    return tuple(probes)


def _check_selectors(file: str, scene: Scene) -> None:
    """Every support and load must pick at least one piece of boundary."""
    items = [(f"supports[{i}]", s.selector) for i, s in enumerate(scene.supports)]
    items += [(f"loads[{i}]", load.selector) for i, load in enumerate(scene.loads)]
    for key, selector in items:
        if len(select_segments(scene, selector)) > 0:
            continue
        if selector.side is not None:
            raise SceneError(file, f"{key}.side",
                             f"matches no boundary edge: no body edge lies on the {selector.side} "
                             "side of the bounding box of all bodies")
        if selector.segment is not None:
            raise SceneError(file, f"{key}.segment",
                             "matches no boundary segment: no body edge is collinear with it and overlaps it")
        raise SceneError(file, f"{key}.body", "matches no boundary edge")


# --------------------------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------------------------


def parse_scene(data: dict, path: str = "<scene>") -> Scene:
    """Validate an already-parsed TOML document and resolve every default; raises SceneError."""
    file = str(path)
    doc = _Table(file, "", data, SECTIONS)
    name, plane, gravity = _read_head(doc)
    mesh = _read_mesh(doc)
    analysis = _read_analysis(doc)
    materials = _read_materials(doc, needs_density=gravity == 0.0 and analysis.dynamic == "on")
    bodies, _ = _read_bodies(doc, materials, mesh)
    polygons = [body_polygon(b) for b in bodies]
    _check_mesh_size(file, mesh, polygons)
    water = _read_water(doc)
    cracks = tuple(_read_crack(t, water is not None, polygons)
                   for t in doc.array_of_tables("cracks", _KEYS["cracks"]))
    _check_crack_overlaps(file, cracks, MIN_FEATURE * mesh.size)
    supports = tuple(_read_support(t, bodies) for t in doc.array_of_tables("supports", _KEYS["supports"]))
    loads = tuple(_read_load(t, bodies) for t in doc.array_of_tables("loads", _KEYS["loads"]))
    fracture = _read_fracture(doc, mesh)
    _check_r0(file, fracture, cracks, bodies, polygons)
    joints, contact = _read_joints(doc), _read_contact(doc)
    cracks = _read_crack_joints(doc, cracks, joints)
    laws = _read_interfaces(doc, bodies, joints)
    interfaces = bool(cracks) or len(bodies) > 1  # otherwise nothing can come into contact
    dynamic = _read_dynamic(doc)
    scene = Scene(
        path=file, name=name, plane=plane, gravity=gravity, mesh=mesh, materials=materials,
        bodies=bodies, cracks=cracks, water=water, supports=supports, loads=loads,
        fracture=fracture,
        joints=joints if interfaces else None,
        contact=contact if interfaces else None,
        analysis=analysis,
        dynamic=None if analysis.dynamic == "off" else dynamic,
        output=_read_output(doc, name, analysis),
        solver=_read_solver(doc),
        probes=_read_probes(doc, polygons),
        interfaces=laws,
    )
    _check_selectors(file, scene)
    doc.table("run", _KEYS["run"])       # a record of an earlier run: read, checked, unused
    return scene


def _syntax_message(err: tomllib.TOMLDecodeError) -> str:
    """'Expected ... (at line 3, column 5)' -> 'TOML syntax error at line 3, column 5: Expected ...'."""
    text = str(err)
    m = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*$", text)
    if m:
        return f"TOML syntax error at line {m.group(1)}, column {m.group(2)}: {text[:m.start()]}"
    return f"TOML syntax error: {text}"


def load_scene(path: str | os.PathLike) -> Scene:
    """Read and validate a scene file; raises SceneError."""
    file = os.fspath(path)
    try:
        with open(file, "rb") as stream:
            data = tomllib.load(stream)
    except FileNotFoundError:
        raise SceneError(file, "", "no such scene file") from None
    except OSError as err:
        raise SceneError(file, "", f"cannot read the scene file: {err.strerror or err}") from None
    except UnicodeDecodeError:
        raise SceneError(file, "", "not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as err:
        raise SceneError(file, "", _syntax_message(err)) from None
    return parse_scene(data, file)


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------


def _coords(points: Iterable[Point]) -> list[list[float]]:
    return [[float(x), float(y)] for x, y in points]


def _without_none(table: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in table.items() if v is not None}


def _selector_table(selector: Selector) -> dict[str, Any]:
    if selector.segment is not None:
        return {"segment": _coords(selector.segment)}
    return _without_none({"side": selector.side, "body": selector.body})


def _material_table(m: Material) -> dict[str, Any]:
    return _without_none({
        "young": m.young, "poisson": m.poisson, "unit_weight": m.unit_weight, "density": m.density,
        "tensile_strength": m.tensile_strength, "fracture_toughness": m.fracture_toughness,
    })


def _body_table(b: Body, with_name: bool) -> dict[str, Any]:
    table: dict[str, Any] = {"name": b.name} if with_name else {}
    table.update(material=b.material, boundary=_coords(b.boundary), holes=[_coords(h) for h in b.holes])
    return table


def _law_table(j: Joints) -> dict[str, Any]:
    return {"friction_angle": j.friction_angle, "cohesion": j.cohesion,
            "tensile_strength": j.tensile_strength}


def scene_document(scene: Scene) -> dict[str, Any]:
    """The resolved scene as a TOML-ready dict, in the short forms where they apply."""
    doc: dict[str, Any] = {
        "scene": {"name": scene.name, "plane": scene.plane, "gravity": scene.gravity},
        "mesh": {"size": scene.mesh.size, "origin": list(scene.mesh.origin)},
    }
    if list(scene.materials) == [DEFAULT_MATERIAL]:
        doc["material"] = _material_table(scene.materials[DEFAULT_MATERIAL])
    else:
        doc["materials"] = {name: _material_table(m) for name, m in scene.materials.items()}
    if len(scene.bodies) == 1 and scene.bodies[0].name == DOMAIN_BODY:
        doc["domain"] = _body_table(scene.bodies[0], with_name=False)
    else:
        doc["bodies"] = [_body_table(b, with_name=True) for b in scene.bodies]
    if scene.cracks:
        doc["cracks"] = [{"points": _coords(c.points), "grow": c.grow, "water": c.water,
                          "pressure": c.pressure,
                          **({"joints": _law_table(c.joints)} if c.joints is not None else {})}
                         for c in scene.cracks]
    if scene.water is not None:
        w = scene.water
        doc["water"] = _without_none({"level": w.level, "unit_weight": w.unit_weight,
                                      "start_level": w.start_level,
                                      "increments": w.increments if w.start_level is not None
                                      else None, "exit": w.exit})
    if scene.supports:
        doc["supports"] = [{**_selector_table(s.selector), "fix": s.fix,
                            "displacement": list(s.displacement)} for s in scene.supports]
    if scene.loads:
        doc["loads"] = [{**_selector_table(l.selector),
                         **_without_none({"traction": l.traction and list(l.traction),
                                          "pressure": l.pressure})} for l in scene.loads]
    if scene.fracture is not None:
        f = scene.fracture
        doc["fracture"] = _without_none({"method": f.method, "r0": f.r0, "growth_length": f.growth_length,
                                         "max_events": f.max_events})
    if scene.joints is not None:
        j = scene.joints
        doc["joints"] = {"friction_angle": j.friction_angle, "cohesion": j.cohesion,
                         "tensile_strength": j.tensile_strength}
    if scene.interfaces:
        doc["interfaces"] = [{"bodies": list(i.bodies), **_law_table(i.joints)}
                             for i in scene.interfaces]
    if scene.contact is not None:
        doc["contact"] = {"penalty": scene.contact.penalty, "max_iterations": scene.contact.max_iterations}
    doc["analysis"] = {"static": scene.analysis.static, "dynamic": scene.analysis.dynamic}
    if scene.dynamic is not None:
        d = scene.dynamic
        doc["dynamic"] = {"duration": d.duration, "time_step": d.time_step, "beta": d.beta, "gamma": d.gamma,
                         "friction_lag": d.friction_lag, "stiffness_damping": d.stiffness_damping}
    doc["output"] = {"dir": scene.output.dir, "every": scene.output.every,
                     "checkpoint_every": scene.output.checkpoint_every}
    if scene.solver:
        doc["solver"] = dict(scene.solver)
    if scene.probes:
        doc["probes"] = [{"name": p.name, "point": list(p.point)} for p in scene.probes]
    return doc


_NUMBER = r"[-+0-9.eE]+|[-+]?inf|nan"
_MULTILINE_NUMBERS = re.compile(rf"\[\n(?:[ ]*(?:{_NUMBER}),\n)+[ ]*\]")


def _compact_number_arrays(text: str) -> str:
    """Put arrays of plain numbers (points) on one line: the writer spreads every item out."""
    def join(m: re.Match[str]) -> str:
        items = [line.strip().rstrip(",") for line in m.group(0).splitlines()[1:-1]]
        return "[" + ", ".join(items) + "]"
    return _MULTILINE_NUMBERS.sub(join, text)


def _section_toml(name: str, value: dict[str, Any] | list[dict[str, Any]]) -> str:
    """One section; arrays of tables always as [[name]] blocks, however short their items."""
    if isinstance(value, list):
        return "\n".join(_table_item_toml(name, item) for item in value)
    return tomli_w.dumps({name: value})


def _table_item_toml(name: str, item: dict[str, Any]) -> str:
    """One [[name]] block; its sub-tables (a crack's joints) as [name.key] after it, so that
    they stay inside the item."""
    flat = {k: v for k, v in item.items() if not isinstance(v, dict)}
    text = f"[[{name}]]\n" + tomli_w.dumps(flat)
    for key, sub in item.items():
        if isinstance(sub, dict):
            text += f"\n[{name}.{key}]\n" + tomli_w.dumps(sub)
    return text


def run_record_toml(record: dict[str, Any]) -> str:
    """The [run] table that a resolved scene ends with: what a run actually used."""
    return "\n" + _compact_number_arrays(_section_toml("run", _without_none(record)))


def scene_to_toml(scene: Scene) -> str:
    """The resolved scene as TOML, every default filled in; load_scene reads it back equal."""
    header = f"# Scene {json.dumps(scene.name)} as resolved by pmm: every default filled in.\n\n"
    body = "\n".join(_section_toml(name, value) for name, value in scene_document(scene).items())
    return header + _compact_number_arrays(body)

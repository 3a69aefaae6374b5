"""A static elasticity problem in plain arrays, independent of the scene file and of PETSc.

The scene file maps onto it (``problem_from_scene``); tests build it directly, for instance to
prescribe an affine displacement, which the file format does not need.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import shapely

from .fem.elasticity import elastic_matrix
from .selectors import select_segments

Field = Callable[[np.ndarray], np.ndarray]   # points (m, 2) -> values (m, 2)


@dataclass(frozen=True)
class MaterialData:
    young: float
    poisson: float
    unit_weight: float = 0.0
    tensile_strength: float | None = None     # Pa
    fracture_toughness: float | None = None   # Pa m^0.5


@dataclass(frozen=True)
class Dirichlet:
    """Displacement imposed on boundary segments (k, 6) [body, ring, x0, y0, x1, y1]."""

    segments: np.ndarray
    fix: str = "xy"
    value: Field | None = None          # None: zero displacement


@dataclass(frozen=True)
class Neumann:
    """A traction (global components) or a normal pressure (into the body) on segments."""

    segments: np.ndarray
    traction: tuple[float, float] | None = None
    pressure: float | None = None


@dataclass(frozen=True)
class CrackData:
    points: np.ndarray                  # (k, 2) open polyline
    pressure: float = 0.0               # uniform face pressure pushing the faces apart
    water: bool = False                 # faces below the water level take hydrostatic pressure
    grow: bool = True                   # its ends inside a body are tips that may grow


@dataclass(frozen=True)
class Problem:
    h: float
    bodies: list[shapely.Polygon]
    body_material: np.ndarray           # (nbodies,) index into materials
    materials: list[MaterialData]
    plane: str = "strain"
    origin: tuple[float, float] = (0.0, 0.0)
    cracks: list[CrackData] = field(default_factory=list)
    water_level: float | None = None
    water_unit_weight: float = 9810.0
    water_exit: str = "drained"         # a through crack's exit below the level: drained / standing
    dirichlet: list[Dirichlet] = field(default_factory=list)
    neumann: list[Neumann] = field(default_factory=list)
    body_force: Field | None = None     # extra body force per unit volume (tests)
    body_names: tuple[str, ...] = ()    # the scene's names of the bodies (messages)

    def D(self) -> np.ndarray:
        """Elastic matrices (nmaterials, 3, 3)."""
        return np.stack([elastic_matrix(m.young, m.poisson, self.plane) for m in self.materials])

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        b = np.array([p.bounds for p in self.bodies])
        return (b[:, 0].min(), b[:, 1].min(), b[:, 2].max(), b[:, 3].max())


def body_polygon(boundary, holes=()) -> shapely.Polygon:
    """A shapely polygon with the outer ring counter-clockwise and holes clockwise."""
    return shapely.orient_polygons(shapely.Polygon(boundary, list(holes)))


def imposed(displacement) -> Field | None:
    """The field of a support's imposed displacement: None for zero (nothing to integrate)."""
    g = np.asarray(displacement, float)
    if not np.any(g):
        return None
    return lambda x: np.broadcast_to(g, x.shape)


def problem_from_scene(scene) -> Problem:
    """Map a validated Scene onto a Problem (gravity becomes unit weight along -y)."""
    names = list(scene.materials)
    materials = [MaterialData(m.young, m.poisson, m.unit_weight if scene.gravity > 0 else 0.0,
                              m.tensile_strength, m.fracture_toughness)
                 for m in scene.materials.values()]
    bodies = [body_polygon(b.boundary, b.holes) for b in scene.bodies]
    body_material = np.array([names.index(b.material) for b in scene.bodies])
    cracks = [CrackData(np.asarray(c.points, float), c.pressure,
                        c.water and scene.water is not None, c.grow) for c in scene.cracks]
    dirichlet = [Dirichlet(select_segments(scene, s.selector), s.fix, imposed(s.displacement))
                 for s in scene.supports]
    neumann = [Neumann(select_segments(scene, ld.selector),
                       tuple(ld.traction) if ld.traction is not None else None, ld.pressure)
               for ld in scene.loads]
    return Problem(
        h=scene.mesh.size, bodies=bodies, body_material=body_material, materials=materials,
        plane=scene.plane, origin=tuple(scene.mesh.origin), cracks=cracks,
        water_level=scene.water.level if scene.water else None,
        water_unit_weight=scene.water.unit_weight if scene.water else 9810.0,
        water_exit=scene.water.exit if scene.water else "drained",
        dirichlet=dirichlet, neumann=neumann, body_names=tuple(b.name for b in scene.bodies))

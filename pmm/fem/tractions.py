"""Surface loads on piece edges: tractions, normal pressures, and water in cracks.

A traction linear along an edge times the linear phi is quadratic, so 2-point Gauss is exact.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from ..geometry.grid import Grid
from .edges import Edges
from .elasticity import shape_values
from .supports import GAUSS_T, GAUSS_W

if TYPE_CHECKING:
    from ..problem import Problem


def edge_load(grid: Grid, tri: np.ndarray, edges: Edges, traction_at) -> np.ndarray:
    """f_e (m, 6): int phi_k t ds over each edge; ``traction_at(points (m, 2)) -> (m, 2)``."""
    m = len(edges.piece)
    f = np.zeros((m, 6))
    if m == 0:
        return f
    L = edges.length
    t_piece = tri[edges.piece]
    for t, w in zip(GAUSS_T, GAUSS_W):
        x = edges.xy[:, 0] + t * (edges.xy[:, 1] - edges.xy[:, 0])
        phi = shape_values(grid, t_piece, x) * (w * L)[:, None]
        tr = traction_at(x)
        f[:, 0::2] += phi * tr[:, :1]
        f[:, 1::2] += phi * tr[:, 1:]
    return f


def clip_below(edges: Edges, level: float) -> Edges:
    """The parts of edges below the elevation ``level`` (water stands below it)."""
    y0, y1 = edges.xy[:, 0, 1], edges.xy[:, 1, 1]
    below0, below1 = y0 < level, y1 < level
    keep = below0 | below1
    xy = edges.xy.copy()
    cross = keep & (below0 != below1)
    t = (level - y0[cross]) / (y1[cross] - y0[cross])
    pt = edges.xy[cross, 0] + t[:, None] * (edges.xy[cross, 1] - edges.xy[cross, 0])
    end = np.where(below0[cross], 1, 0)          # the end that is above the level moves
    xy[np.flatnonzero(cross), end] = pt
    return Edges(edges.piece[keep], xy[keep])


def pressure_load(grid: Grid, tri: np.ndarray, edges: Edges, pressure_at) -> np.ndarray:
    """f_e for a normal pressure ``pressure_at(points) -> (m,)`` pushing into the piece."""
    n = edges.normal

    def traction(x: np.ndarray) -> np.ndarray:
        return -pressure_at(x)[:, None] * n

    return edge_load(grid, tri, edges, traction)


#: an end of a crack within this fraction of h of a body's boundary (or outside) opens there
MOUTH_TOL = 1e-3
#: a drained crack's water stands down its segments within 10 degrees of the vertical (Hoek &
#: Bray's tension crack, which a mass leaning away holds open); below the last of them is the
#: sliding surface the mass presses shut, along which the water seeps out to the exit
TENSION_CRACK_DEG = 80.0


def crack_water(problem: Problem, crack: int) -> CrackWater | None:
    """The water in crack ``crack`` of ``problem`` (None when it takes none)."""
    c = problem.cracks[crack]
    if not c.water or problem.water_level is None:
        return None
    import shapely
    path = np.asarray(c.points, float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    level, gw = float(problem.water_level), float(problem.water_unit_weight)
    inside = shapely.union_all(problem.bodies)
    ends = shapely.points(path[[0, -1]])
    open_end = shapely.distance(ends, inside.boundary) <= MOUTH_TOL * problem.h
    open_end |= ~shapely.contains(inside, ends)
    if not open_end.all() or problem.water_exit == "standing":
        return CrackWater(path, s, level, gw, None)
    # the part of the path inside the bodies, from its upper mouth to its exit
    line = shapely.LineString(path)
    lo, hi = (float(line.project(shapely.points(p))) for p in
              shapely.get_coordinates(line.intersection(inside))[[0, -1]])
    if np.interp(lo, s, path[:, 1]) < np.interp(hi, s, path[:, 1]):
        lo, hi = hi, lo
    if np.interp(hi, s, path[:, 1]) >= level:
        return CrackWater(path, s, level, gw, None)          # the exit is dry: it stands
    # the tension crack's base: the lower end of the last segment before the exit's own that
    # runs down steeper than TENSION_CRACK_DEG (none: the water cannot stand at all)
    way = 1.0 if hi > lo else -1.0
    ends_s = np.clip(s, min(lo, hi), max(lo, hi))
    first, last = (ends_s[:-1], ends_s[1:]) if way > 0 else (ends_s[1:], ends_s[:-1])
    y0, y1 = np.interp(first, s, path[:, 1]), np.interp(last, s, path[:, 1])
    run = np.abs(last - first)
    down = (y0 - y1 > 0) & (y0 - y1 >= np.sin(np.radians(TENSION_CRACK_DEG)) * run) & (run > 0)
    down &= last != hi                                     # the exit's own segment drains
    k = np.flatnonzero(down)
    base = lo if len(k) == 0 else float(last[k[-1]] if way > 0 else last[k[0]])
    y_base = float(np.interp(base, s, path[:, 1]))
    return CrackWater(path, s, level, gw, (base, gw * max(level - y_base, 0.0), hi))


class CrackWater:
    """Water in one crack. While the crack is shut at an end inside a body (a tip), or its
    lower mouth is at or above the level, the water stands: gamma_w (level - y) below the
    level. When the crack runs through (both ends on a body's boundary) and its lower mouth,
    the exit, is below the level, the water drains there, as Hoek & Bray take it for a
    tension crack and a sliding surface: it stands in the tension crack (down to the lower end
    of the path's last segment steeper than TENSION_CRACK_DEG, the exit's own segment left
    out) and its pressure falls linearly along the rest of the path to zero at the exit
    (never above the standing water's)."""

    def __init__(self, path: np.ndarray, s: np.ndarray, level: float, unit_weight: float,
                 drained: tuple[float, float, float] | None):
        self.path, self.s, self.level, self.unit_weight = path, s, level, unit_weight
        self.drained = drained      # (arc length of the base, its pressure, arc length of the exit)

    def arc_length(self, x: np.ndarray) -> np.ndarray:
        """Arc length along the path of each point's nearest point on it (m,)."""
        a, d = self.path[:-1], np.diff(self.path, axis=0)
        rel = x[:, None, :] - a[None]
        t = np.clip(np.einsum("msk,sk->ms", rel, d) / np.einsum("sk,sk->s", d, d), 0.0, 1.0)
        dist = np.linalg.norm(rel - t[..., None] * d[None], axis=2)
        k = np.argmin(dist, axis=1)
        return self.s[k] + t[np.arange(len(x)), k] * np.linalg.norm(d[k], axis=1)

    def pressure(self, x: np.ndarray) -> np.ndarray:
        """Water pressure (Pa) at points on the path (m, 2)."""
        x = np.asarray(x, float).reshape(-1, 2)
        standing = self.unit_weight * np.maximum(self.level - x[:, 1], 0.0)
        if self.drained is None:
            return standing
        base, p_base, exit_ = self.drained
        f = np.clip((self.arc_length(x) - base) / (exit_ - base), 0.0, 1.0)
        return np.minimum(standing, np.where(f > 0, p_base * (1.0 - f), standing))


def water_face_loads(grid: Grid, tri: np.ndarray, faces: Edges, face_crack: np.ndarray,
                     problem: Problem) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """f_e and pieces of the water pressure on crack faces (``face_crack``: crack per face)."""
    fs, fp = [], []
    for k in np.unique(face_crack):
        water = crack_water(problem, int(k))
        if water is None:
            continue
        e = clip_below(faces.subset(face_crack == k), water.level)
        fs.append(pressure_load(grid, tri, e, water.pressure))
        fp.append(e.piece)
    return fs, fp

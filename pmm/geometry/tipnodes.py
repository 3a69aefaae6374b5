"""A node on every crack tip: the grid node nearest each tip is moved onto it.

With constant covers on the grid's linear partition of unity, a tip inside a triangle leaves
that triangle one piece, so the jump stops at its entry edge and the covers of the triangles
behind it span both faces. With the nearest node on the tip the crack ends at a node: the stars
of the nodes next to it are cut through and the jump reaches the tip, as in body-fitted P1 with
the tip at a node. The nearest node lies within its Voronoi hexagon of the tip, so the six
triangles around it stay valid (their smallest angle 30 degrees at worst) and the topology,
the node ids and the cover numbering are the grid's: only those triangles change shape.

Only interior tips get a node: a crack end strictly inside a body, on no other crack. A tip whose
nearest node is, or is next to, a node another tip moved keeps the grid as it is (two moved
nodes on one triangle could flatten it).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import shapely

from .grid import Grid

#: a crack end closer than this (relative to h) to a body's boundary or another crack is no tip
TIP_TOL = 1e-6
#: nodes this close (relative to h) to being the nearest to a tip tie, and the lowest id of
#: them is moved: a tip on the bisector of two nodes (any x a multiple of h/2 from the grid's
#: origin) would otherwise have its node picked by round-off, and the answer with it
TIE = 1e-6


def interior_tips(bodies: list[shapely.Polygon], cracks: list[np.ndarray], h: float) -> np.ndarray:
    """Crack ends (k, 2) strictly inside a body and on no other crack, in crack order."""
    tol = TIP_TOL * h
    lines = [shapely.linestrings(np.asarray(c, float)) for c in cracks]
    out = []
    for k, c in enumerate(cracks):
        pts = np.asarray(c, float)
        for p in (pts[0], pts[-1]):
            pt = shapely.Point(p)
            inside = any(b.contains(pt) and b.boundary.distance(pt) > tol for b in bodies)
            if inside and not any(j != k and line.distance(pt) <= tol
                                  for j, line in enumerate(lines)):
                out.append(p)
    return np.array(out, dtype=float).reshape(-1, 2)


def with_tip_nodes(grid: Grid, bodies: list[shapely.Polygon], cracks: list[np.ndarray]) -> Grid:
    """``grid`` with the node nearest each interior tip moved onto it (any earlier moves
    undone; of nodes tied within TIE h, the lowest id)."""
    grid = replace(grid, moved=())
    tips = interior_tips(bodies, cracks, grid.h)
    if len(tips) == 0:
        return grid
    tri = grid.locate(tips)
    moved: dict[int, tuple[float, float]] = {}
    for p, t in zip(tips, tri):
        if t < 0:
            continue
        nodes = grid.triangle_nodes(np.array([t]))[0]
        xy = grid.regular_xy(nodes)
        d = np.hypot(*(xy - p).T)
        n = int(nodes[d <= d.min() + TIE * grid.h].min())
        if any(_adjacent(grid, n, m) for m in moved):
            continue
        moved[n] = (float(p[0]), float(p[1]))
    return replace(grid, moved=tuple((n,) + moved[n] for n in sorted(moved)))


def _adjacent(grid: Grid, a: int, b: int) -> bool:
    """Whether nodes a and b are equal or joined by a grid edge."""
    return a == b or bool(np.isin(b, grid.triangle_nodes(grid.star_triangles([a]))))


def changed_triangles(old: Grid, new: Grid) -> np.ndarray:
    """Ids (ascending) of the triangles whose shape differs between two placements of the
    grid's nodes (the stars of the nodes moved in one and not, or elsewhere, in the other)."""
    a, b = set(old.moved), set(new.moved)
    nodes = np.unique(np.array([m[0] for m in a ^ b], dtype=np.int64))
    return new.star_triangles(nodes)

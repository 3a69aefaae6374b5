"""The manifold discretization of a Problem: grid, pieces, covers and the loaded edges."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .fem.edges import Edges, crack_faces, cut_edges, on_segments
from .geometry.covers import Covers, build_covers, update_covers
from .geometry.grid import Grid, grid_covering
from .geometry.pieces import Pieces, build_pieces, recut
from .problem import Problem


@dataclass(frozen=True)
class Discretization:
    grid: Grid
    pieces: Pieces
    covers: Covers
    material: np.ndarray               # (npieces,) material index
    supports: list[Edges]              # per Problem.dirichlet
    loads: list[Edges]                 # per Problem.neumann
    faces: Edges                       # crack faces
    face_crack: np.ndarray             # (nfaces,) crack index of each face

    @property
    def n_dofs(self) -> int:
        return 2 * self.covers.n


def boundary_tolerance(problem: Problem) -> float:
    """How close an edge must be to a boundary segment to lie on it: far below any sliver."""
    xmin, ymin, xmax, ymax = problem.bounds
    return 1e-12 * max(np.hypot(xmax - xmin, ymax - ymin), abs(xmin), abs(xmax), abs(ymin),
                       abs(ymax), problem.h)


def discretize(problem: Problem) -> Discretization:
    """Cut the grid by the bodies and cracks, find the covers and the loaded edges."""
    grid = grid_covering(problem.bounds, problem.h, problem.origin)
    pieces = build_pieces(grid, problem.bodies, [c.points for c in problem.cracks])
    return _with_edges(problem, grid, pieces, build_covers(grid, pieces))


def rediscretize(problem: Problem, old: Discretization,
                 new_segments: list[np.ndarray]) -> tuple[Discretization, dict[str, int]]:
    """The discretization after cracks grew by ``new_segments`` (each (2, 2)): only the
    triangles they touch are re-cut and only the covers of those triangles' nodes re-found.
    Equal to ``discretize(problem)``; also says how much was redone."""
    pieces, affected, splice = recut(old.grid, old.pieces, problem.bodies,
                                     [c.points for c in problem.cracks], new_segments)
    covers, redone = update_covers(old.grid, pieces, old.covers, splice, affected)
    stats = {"triangles_recut": len(affected), "pieces_recut": int(splice.count.sum()),
             "covers_refound": redone}
    return _with_edges(problem, old.grid, pieces, covers), stats


def _with_edges(problem: Problem, grid: Grid, pieces: Pieces, covers: Covers) -> Discretization:
    """Attach the supported, loaded and crack-face edges (only cut pieces have any)."""
    cracks = [c.points for c in problem.cracks]
    edges = cut_edges(pieces)
    tol = boundary_tolerance(problem)
    supports = [edges.subset(on_segments(edges, pieces.body, d.segments, tol))
                for d in problem.dirichlet]
    loads = [edges.subset(on_segments(edges, pieces.body, n.segments, tol))
             for n in problem.neumann]
    faces, face_crack = crack_faces(edges, cracks, problem.h)
    return Discretization(grid, pieces, covers, problem.body_material[pieces.body], supports,
                          loads, faces, face_crack)

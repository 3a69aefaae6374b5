"""Shared set-up of the tests: PETSc initialised once, a serial static solve, boundary segments.

PETSc is initialised with no command-line options (pytest's own arguments are not PETSc's),
and the default direct solver (MUMPS LU) is put in the options database. The solve helpers run
on PETSc.COMM_SELF, so on any number of ranks each rank solves the whole problem by itself.
"""

from __future__ import annotations

import gc
import sys
from dataclasses import dataclass

import numpy as np
import pytest

try:
    import petsc4py

    if "petsc4py.PETSc" not in sys.modules:
        petsc4py.init([])
    from petsc4py import PETSc

    from pmm.solvers.options import apply_solver_options

    apply_solver_options({})
except ImportError:  # the tests that do not solve still run
    PETSc = None


@pytest.fixture(autouse=True)
def _collect_garbage():
    """Destroy unreferenced PETSc objects after each test, not at an arbitrary later point."""
    yield
    gc.collect()


@dataclass
class Solved:
    """A problem, its discretization and its serial solution, with evaluation helpers."""

    problem: object
    disc: object
    solution: object
    piece_u: np.ndarray            # (npieces, 6) cover displacements of every piece

    @property
    def D(self) -> np.ndarray:
        return self.problem.D()

    def piece_of(self, xy) -> np.ndarray:
        """The piece that holds each point (m, 2)."""
        from pmm.fields import piece_at

        xy = np.atleast_2d(np.asarray(xy, float))
        return np.array([piece_at(self.disc, p) for p in xy], dtype=np.int64)

    def u_at(self, xy, pieces=None) -> np.ndarray:
        """u (m, 2) at points (m, 2), in the given pieces (default: those holding them)."""
        from pmm.fields import displacement_at

        xy = np.atleast_2d(np.asarray(xy, float))
        pieces = self.piece_of(xy) if pieces is None else np.asarray(pieces, dtype=np.int64)
        assert np.all(pieces >= 0), "a point lies outside every piece"
        return displacement_at(self.disc, pieces, self.piece_u[pieces], xy)

    def stress(self, pieces=None) -> np.ndarray:
        """Constant stress (m, 3) (xx, yy, xy) of the given pieces (all by default)."""
        from pmm.fields import piece_stress

        if pieces is None:
            pieces = np.arange(len(self.disc.pieces))
        pieces = np.asarray(pieces, dtype=np.int64)
        return piece_stress(self.disc, self.D, pieces, self.piece_u[pieces])

    def stress_at(self, xy) -> np.ndarray:
        """Stress (m, 3) of the pieces that hold the points (m, 2)."""
        return self.stress(self.piece_of(xy))

    def vertex_values(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every vertex of every piece's outer ring: (points (v, 2), piece (v,), u (v, 2))."""
        xy, offsets = self.disc.pieces.outer_rings()
        piece = np.repeat(np.arange(len(offsets) - 1), np.diff(offsets))
        return xy, piece, self.u_at(xy, piece)


def _solve(problem) -> Solved:
    """Discretize and solve a Problem on one rank; every piece is owned by that rank."""
    if PETSc is None:
        pytest.skip("petsc4py is not available")
    from pmm.discretize import discretize
    from pmm.solvers.static import solve_static

    disc = discretize(problem)
    sol = solve_static(problem, disc, PETSc.COMM_SELF)
    assert np.array_equal(sol.layout.pieces, np.arange(len(disc.pieces)))
    return Solved(problem, disc, sol, sol.piece_u())


@pytest.fixture(scope="session")
def solve():
    """solve(problem) -> Solved: discretize and solve serially."""
    return _solve


@pytest.fixture(scope="session")
def shared_solve():
    """shared_solve(key, build) -> Solved: the serial solve of ``build()``, done once for the
    session under ``key``, for tests in different modules that read different outputs of the
    same problem (it stays in memory until the session ends: for a few large ones only)."""
    cache: dict = {}

    def get(key, build) -> Solved:
        if key not in cache:
            cache[key] = _solve(build())
        return cache[key]

    return get


def _polyline_segments(points, body: int = 0, ring: int = 0, closed: bool = False) -> np.ndarray:
    """Boundary segments (k, 6) [body, ring, x0, y0, x1, y1] along a polyline or a closed ring."""
    p = np.asarray(points, float).reshape(-1, 2)
    if closed and not np.array_equal(p[0], p[-1]):
        p = np.vstack([p, p[:1]])
    k = len(p) - 1
    return np.hstack([np.tile([float(body), float(ring)], (k, 1)), p[:-1], p[1:]])


def _ring_segments(polygon, body: int = 0) -> np.ndarray:
    """Every boundary edge of a polygon, in its own orientation: the outer ring, then the holes."""
    rings = [polygon.exterior, *polygon.interiors]
    return np.vstack([_polyline_segments(np.asarray(r.coords), body, k)
                      for k, r in enumerate(rings)])


@pytest.fixture(scope="session")
def polyline_segments():
    """polyline_segments(points, body=0, ring=0, closed=False) -> (k, 6) segments."""
    return _polyline_segments


@pytest.fixture(scope="session")
def ring_segments():
    """ring_segments(polygon, body=0) -> (k, 6) segments of every ring of the polygon."""
    return _ring_segments

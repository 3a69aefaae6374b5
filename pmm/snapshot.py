"""What one step writes: the rank's pieces with their fields, the cracks, the probe values."""

from __future__ import annotations

import numpy as np

from .discretize import Discretization
from .fem.elasticity import von_mises
from .fields import displacement_at, piece_at, piece_stress
from .io import PolyData
from .problem import Problem
from .solvers.static import StaticSolution


def piece_fields(problem: Problem, disc: Discretization, sol: StaticSolution | None,
                 rank: int = 0, size: int = 1) -> PolyData:
    """Polygons of the rank's pieces, each with its own vertices, and their fields.

    Without a solution (a state that was not solved) the fields are zero.
    """
    if sol is None:
        return _unsolved_fields(disc, rank, size)
    owned = sol.layout.pieces
    pts, offsets = disc.pieces.outer_rings()
    counts = np.diff(offsets)[owned]
    starts = offsets[:-1][owned]
    local_off = np.concatenate([[0], np.cumsum(counts)])
    idx = np.repeat(starts - local_off[:-1], counts) + np.arange(local_off[-1])
    xy = pts[idx]
    vertex_piece = np.repeat(np.arange(len(owned)), counts)
    pu = sol.piece_u()
    u = displacement_at(disc, owned[vertex_piece], pu[vertex_piece], xy)
    D = problem.D()
    stress = piece_stress(disc, D, owned, pu)
    nu = np.array([m.poisson for m in problem.materials])[disc.material[owned]]
    return PolyData(
        points=xy, offsets=local_off,
        point_data={"displacement": u},
        cell_data={"stress": stress, "von_mises": von_mises(stress, nu, problem.plane),
                   "body": disc.pieces.body[owned].astype(np.int32),
                   "material": disc.material[owned].astype(np.int32)})


def crack_lines(problem: Problem, rank: int) -> PolyData:
    """The crack polylines (on rank 0) with face state and water pressure at their vertices."""
    if rank != 0 or not problem.cracks:
        return PolyData.empty()
    pts = [c.points for c in problem.cracks]
    xy = np.concatenate(pts)
    offsets = np.concatenate([[0], np.cumsum([len(p) for p in pts])])
    water = np.zeros(len(xy))
    if problem.water_level is not None:
        wet = np.repeat([c.water for c in problem.cracks], [len(p) for p in pts])
        water = np.where(wet, problem.water_unit_weight
                         * np.maximum(problem.water_level - xy[:, 1], 0.0), 0.0)
    return PolyData(points=xy, offsets=offsets, point_data={"water_pressure": water},
                    cell_data={"state": np.zeros(len(pts), np.int32),          # 0 open
                               "crack": np.arange(len(pts), dtype=np.int32),
                               "pressure": np.array([c.pressure for c in problem.cracks])})


def probe_values(problem: Problem, disc: Discretization, sol: StaticSolution,
                 points: list[np.ndarray]) -> list[dict | None]:
    """Displacement and stress at each probe, on the rank that owns the probe's piece (else None)."""
    out: list[dict | None] = []
    owned = sol.layout.pieces
    pu = sol.piece_u()
    D = problem.D()
    for p in points:
        k = piece_at(disc, p)
        loc = np.flatnonzero(owned == k)
        if k < 0 or len(loc) == 0:
            out.append(None)
            continue
        u = displacement_at(disc, np.array([k]), pu[loc], np.asarray(p, float)[None])[0]
        s = piece_stress(disc, D, np.array([k]), pu[loc])[0]
        out.append({"displacement": u.tolist(), "stress": s.tolist()})
    return out


def _unsolved_fields(disc: Discretization, rank: int, size: int) -> PolyData:
    """The geometry of a step that has no solution: this rank's share of the pieces, zero fields."""
    n = len(disc.pieces)
    owned = np.arange(n * rank // size, n * (rank + 1) // size)
    pts, offsets = disc.pieces.outer_rings()
    lo, hi = offsets[owned[0]] if len(owned) else 0, offsets[owned[-1] + 1] if len(owned) else 0
    return PolyData(points=pts[lo:hi], offsets=offsets[owned[0]:owned[-1] + 2] - lo
                    if len(owned) else np.zeros(1, np.int64),
                    point_data={"displacement": np.zeros((hi - lo, 2))},
                    cell_data={"stress": np.zeros((len(owned), 3)),
                               "von_mises": np.zeros(len(owned)),
                               "body": disc.pieces.body[owned].astype(np.int32),
                               "material": disc.material[owned].astype(np.int32)})

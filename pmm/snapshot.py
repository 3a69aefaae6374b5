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
    stress = (sol.stress(owned, pu) if hasattr(sol, "stress")   # with a rotation correction
              else piece_stress(disc, D, owned, pu))
    nu = np.array([m.poisson for m in problem.materials])[disc.material[owned]]
    return PolyData(
        points=xy, offsets=local_off,
        point_data={"displacement": u},
        cell_data={"stress": stress, "von_mises": von_mises(stress, nu, problem.plane),
                   "body": disc.pieces.body[owned].astype(np.int32),
                   "material": disc.material[owned].astype(np.int32)})


def crack_faces(problem: Problem, contact, rank: int) -> PolyData:
    """Contact faces (on rank 0): one short segment per contact point, on a crack (its index)
    or between bodies (crack -1), with its state (0 open, 1 stick, 2 slip), water pressure,
    normal gap and contact stresses; without a contact result (a state that was not solved),
    the crack polylines with zero fields."""
    if rank != 0 or (not problem.cracks and contact is None):
        return PolyData.empty()
    if contact is None:
        pts = [np.asarray(c.points, float) for c in problem.cracks]
        xy = np.concatenate(pts)
        offsets = np.concatenate([[0], np.cumsum([len(p) for p in pts])])
        n = len(pts)
        crack = np.arange(n, dtype=np.int32)
        fields = {"state": np.zeros(n, np.int32), "water_pressure": np.zeros(n),
                  "gap_normal": np.zeros(n), "sigma_n": np.zeros(n), "tau": np.zeros(n)}
    else:
        from .contact.iteration import face_pressure
        p = contact.points
        on = np.ones(len(p), dtype=bool)        # crack faces, and body interfaces (crack -1)
        half = 0.5 * (p.weight[on])[:, None] * p.tangent[on]
        xy = np.stack([p.xy[on] - half, p.xy[on] + half], axis=1).reshape(-1, 2)
        offsets = np.arange(0, 2 * on.sum() + 1, 2)
        crack = p.crack[on].astype(np.int32)
        g_n = np.einsum("mk,mk->m", contact.jump[on], p.normal[on])
        g_t = np.einsum("mk,mk->m", contact.jump[on], p.tangent[on])
        state = contact.state[on]
        law = contact.law
        closed = state != 0
        sigma_n = np.where(closed, -law.k_n * g_n, 0.0)
        # the shear stress carried, signed like the tangential gap g_t
        tau = np.where(state == 1, law.k_s * g_t, np.where(
            state == 2, contact.slip_sign[on] * (law.cohesion + np.maximum(sigma_n, 0) * law.tan_phi), 0.0))
        fields = {"state": state.astype(np.int32), "water_pressure": face_pressure(problem, p)[on],
                  "gap_normal": g_n, "sigma_n": sigma_n, "tau": tau}
    return PolyData(points=xy, offsets=offsets, cell_data={"crack": crack, **fields})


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
        s = (sol.stress(np.array([k]), pu[loc]) if hasattr(sol, "stress")
             else piece_stress(disc, D, np.array([k]), pu[loc]))[0]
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

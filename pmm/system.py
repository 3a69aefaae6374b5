"""Element contributions of a rank's pieces to the static system K u = f (numpy only).

Each contribution is a 6x6 matrix or 6-vector on the three covers of one piece; the PETSc layer
sums them through the LGMap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .discretize import Discretization, boundary_tolerance
from .fem.edges import Edges, point_segment_distance
from .fem.elasticity import body_force, piece_stiffness
from .fem.supports import FIX_PROJECTOR, nitsche_matrices, nitsche_rhs
from .fem.tractions import edge_load, pressure_load, water_face_loads
from .problem import Problem


@dataclass(frozen=True)
class Contributions:
    """Element matrices and vectors, each attached to a piece (global piece ids)."""

    k_piece: np.ndarray     # (m,)
    K: np.ndarray           # (m, 6, 6)
    f_piece: np.ndarray     # (q,)
    f: np.ndarray           # (q, 6)


def _owned(edges: Edges, owned_mask: np.ndarray) -> Edges:
    return edges.subset(owned_mask[edges.piece])


def static_contributions(problem: Problem, disc: Discretization, owned: np.ndarray,
                         face_loads: bool = True) -> Contributions:
    """Stiffness, supports and loads of the pieces ``owned`` (global ids); without
    ``face_loads`` the crack faces' pressures are left out (contact applies them)."""
    pieces, grid = disc.pieces, disc.grid
    mask = np.zeros(len(pieces), dtype=bool)
    mask[owned] = True
    D = problem.D()
    mat = disc.material
    Ks = []     # the supports'; the pieces' own stiffness goes first (written in place below)
    kp = [owned]
    fs, fp = [], []

    weight = np.array([m.unit_weight for m in problem.materials])[mat[owned]]
    if np.any(weight != 0):
        force = np.stack([np.zeros_like(weight), -weight], -1)
        fs.append(body_force(grid, pieces.tri[owned], pieces.area[owned],
                             pieces.centroid[owned], force, whole=~pieces.cut[owned]))
        fp.append(owned)
    if problem.body_force is not None:
        fs.append(body_force(grid, pieces.tri[owned], pieces.area[owned], pieces.centroid[owned],
                             problem.body_force(pieces.centroid[owned])))
        fp.append(owned)

    for d, edges in zip(problem.dirichlet, disc.supports):
        e = _owned(edges, mask)
        P = np.broadcast_to(FIX_PROJECTOR[d.fix], (len(e.piece), 2, 2))
        De = D[mat[e.piece]]
        Ks.append(nitsche_matrices(grid, pieces.tri, pieces.area, e, P, De))
        kp.append(e.piece)
        if d.value is not None:
            fs.append(nitsche_rhs(grid, pieces.tri, pieces.area, e, P, De, d.value))
            fp.append(e.piece)

    held = [(_owned(edges, mask), FIX_PROJECTOR[d.fix])
            for d, edges in zip(problem.dirichlet, disc.supports)]
    for n, edges in zip(problem.neumann, disc.loads):
        e = _owned(edges, mask)
        if n.traction is not None:
            t = np.asarray(n.traction, float)
            load = lambda x, t=t: np.broadcast_to(t, x.shape)      # noqa: E731
        else:
            p = float(n.pressure)
            normal = e.normal
            load = lambda x, p=p, nrm=normal: -p * nrm              # noqa: E731
        free = _free_of_supports(e, held, boundary_tolerance(problem))
        fs.append(edge_load(grid, pieces.tri, e, lambda x, f=load, g=free: g(x, f(x))))
        fp.append(e.piece)

    if face_loads:
        fs_faces, fp_faces = crack_face_loads(problem, disc, mask)
        fs += fs_faces
        fp += fp_faces
    m = len(owned)
    K = np.empty((m + sum(len(k) for k in Ks), 6, 6))
    piece_stiffness(grid, pieces.tri[owned], pieces.area[owned], mat[owned], D, out=K[:m])
    if Ks:
        np.concatenate(Ks, out=K[m:])
    return Contributions(np.concatenate(kp), K,
                         np.concatenate(fp) if fp else np.zeros(0, np.int64),
                         np.concatenate(fs) if fs else np.zeros((0, 6)))


def _free_of_supports(loaded: Edges, held: list[tuple[Edges, np.ndarray]], tol: float):
    """The part of a boundary load that a support does not take: at a point of a loaded edge
    that also lies on a supported edge of the same piece, the held components (P) of the
    traction go into the support's reaction, as with a strong support, and only (I - P) t
    loads the body. Nitsche's weak support would otherwise be pushed off its value by t / beta.
    Returns ``free(x, t)`` for the loaded edges' points x (m, 2) and tractions t (m, 2)."""
    pairs = []
    for edges, P in held:
        if len(edges.piece) == 0 or len(loaded.piece) == 0:
            continue
        order = np.argsort(edges.piece, kind="stable")
        lo = np.searchsorted(edges.piece[order], loaded.piece, "left")
        hi = np.searchsorted(edges.piece[order], loaded.piece, "right")
        count = hi - lo
        if not count.any():
            continue
        i = np.repeat(np.arange(len(loaded.piece)), count)      # loaded edge
        j = order[np.repeat(lo, count) + np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count)]
        pairs.append((i, edges.xy[j], P))
    if not pairs:
        return lambda x, t: t

    def free(x: np.ndarray, t: np.ndarray) -> np.ndarray:
        keep = np.broadcast_to(np.eye(2), (len(x), 2, 2)).copy()
        for i, seg, P in pairs:
            on = point_segment_distance(x[i], seg[:, 0], seg[:, 1]) <= tol
            keep[i[on]] = keep[i[on]] @ (np.eye(2) - P)
        return np.einsum("mij,mj->mi", keep, t)
    return free


def crack_face_loads(problem: Problem, disc: Discretization, mask: np.ndarray):
    """Uniform pressure and the water (pmm.fem.tractions.crack_water) on the faces of the
    cracks (pieces in ``mask``)."""
    fs, fp = [], []
    faces = _owned(disc.faces, mask)
    crack = disc.face_crack[mask[disc.faces.piece]]
    uniform = np.array([c.pressure for c in problem.cracks])
    wet = np.array([c.water for c in problem.cracks], dtype=bool)
    tri = disc.pieces.tri
    if len(faces.piece) and np.any(uniform != 0):
        e = faces.subset(uniform[crack] != 0)
        p_e = uniform[crack[uniform[crack] != 0]]
        fs.append(pressure_load(disc.grid, tri, e, lambda x, p=p_e: p))
        fp.append(e.piece)
    if len(faces.piece) and problem.water_level is not None and np.any(wet):
        f_w, p_w = water_face_loads(disc.grid, tri, faces, crack, problem)
        fs += f_w
        fp += p_w
    return fs, fp

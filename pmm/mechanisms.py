"""Rigid motions of the parts of the material: which of them nothing holds, and their names.

A part is a set of pieces joined through shared covers: a body, or a piece of one that cracks cut
off. Its rigid motions in cover space are u_c = t + theta e_z x (x_c - x0) at the covers' math
nodes x_c: a linear field, which every piece interpolates exactly, so it has no strain and the
bulk stiffness does nothing to it. Only supports and contact springs (normal springs of closed
points, shear springs of sticking ones; a slipping point's shear is fixed by Coulomb and holds
nothing) can resist it. The small matrix M = R^T K_hold R (three generalized motions per part:
t_x, t_y and theta L, L the part's size) says which combinations are resisted; its null space,
relative to each motion's bulk stiffness scale, are the free motions of bodies and of groups of
bodies moved together (glued by sticking contact). Numpy only: the products with the assembled
PETSc matrix are made in pmm.solvers.static.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry.covers import cover_part_labels, part_labels
from .graphs import connected_components

#: a generalized motion is free when its stiffness is below this fraction of its bulk scale
FREE_TOL = 1e-10
#: a free motion is driven when the load along it exceeds this fraction of the total load
DRIVEN_TOL = 1e-8


@dataclass(frozen=True)
class RigidModes:
    """The rigid motions of every part, in cover space."""

    cover_part: np.ndarray      # (ncovers,) part of each cover
    xy: np.ndarray              # (ncovers, 2) the covers' math nodes
    center: np.ndarray          # (nparts, 2) x0 of each part
    size: np.ndarray            # (nparts,) L of each part, m
    names: tuple[str, ...]      # (nparts,) "body 'block'", "part 2 of body 'domain' near (x, y)"
    inertia: np.ndarray | None = None   # (nparts, 3, 3) each part's area metric in (t_x, t_y, theta L)

    @property
    def n_parts(self) -> int:
        return len(self.size)

    def values(self, covers: np.ndarray) -> np.ndarray:
        """(m, 2, 3): the displacement of each cover under its part's t_x, t_y and theta L."""
        p = self.cover_part[covers]
        d = (self.xy[covers] - self.center[p]) / self.size[p][:, None]
        out = np.zeros((len(covers), 2, 3))
        out[:, 0, 0] = 1.0
        out[:, 1, 1] = 1.0
        out[:, 0, 2] = -d[:, 1]
        out[:, 1, 2] = d[:, 0]
        return out

    def motion_of(self, V: np.ndarray, q: np.ndarray) -> np.ndarray:
        """The motion (3 nparts,) that the net generalized load q (k,) along the free motions V
        (3 nparts, k) starts in the material as rigid bodies of uniform density: V a with
        (V^T I V) a = q, I the parts' area metric (mass centres and polar moments of their
        pieces), so that a force through the centre translates and a couple rotates."""
        P = self.n_parts
        Vp = V.reshape(P, 3, -1)
        gram = np.einsum("pik,pij,pjl->kl", Vp, self.inertia, Vp)
        return V @ np.linalg.solve(gram, q)

    def vectors(self, covers: np.ndarray, V: np.ndarray) -> np.ndarray:
        """(m, 2, k): the displacement of each cover under generalized motions V (3 nparts, k)."""
        Vp = V.reshape(self.n_parts, 3, -1)[self.cover_part[covers]]
        return np.einsum("mij,mjk->mik", self.values(covers), Vp)


def rigid_modes(disc, body_names: tuple[str, ...] = ()) -> RigidModes:
    """The parts of a discretization, their rigid motions and their names (over every rank
    when the geometry is shared: ``disc.split`` then gives the parts, and the pieces' sums are
    taken over the owned pieces of every rank)."""
    split = getattr(disc, "split", None)
    pieces = disc.pieces
    if split is None:
        piece_part = part_labels(disc.covers)
        cover_part = cover_part_labels(disc.covers, piece_part)
        n_parts = int(piece_part.max()) + 1 if len(piece_part) else 0
        body = np.zeros(n_parts, dtype=np.int64)
        body[piece_part[::-1]] = pieces.body[::-1]
        own = slice(None)
    else:
        piece_part, cover_part, n_parts = disc.piece_parts(), split.cover_part, split.n_parts
        body, own = split.part_body, split.owned
    xy = disc.grid.node_xy(disc.covers.node)
    count = np.bincount(cover_part, minlength=n_parts)
    center = np.stack([np.bincount(cover_part, xy[:, k], n_parts) / count for k in (0, 1)], 1)
    lo = np.full((n_parts, 2), np.inf)
    hi = np.full((n_parts, 2), -np.inf)
    np.minimum.at(lo, cover_part, xy)
    np.maximum.at(hi, cover_part, xy)
    size = np.maximum(np.hypot(*(hi - lo).T), disc.grid.h)
    names = []
    for p in range(n_parts):
        b = int(body[p])
        name = body_names[b] if b < len(body_names) else f"body{b}"
        same = np.flatnonzero(body == b)
        if len(same) == 1:
            names.append(f"body '{name}'")
        else:
            k = int(np.searchsorted(same, p))
            names.append(f"part {k + 1} of body '{name}' near ({_g(center[p, 0])}, "
                         f"{_g(center[p, 1])})")
    # the area metric of each part's rigid motions, from its pieces (their own polar moments
    # left out: pieces are of mesh size)
    pp = piece_part[own]
    d = (pieces.centroid[own] - center[pp]) / size[pp][:, None]
    a = pieces.area[own]
    rows = np.stack([a, 0 * a, -a * d[:, 1], 0 * a, a, a * d[:, 0],
                     -a * d[:, 1], a * d[:, 0], a * (d ** 2).sum(axis=1)], 1)
    inertia = np.stack([np.bincount(pp, rows[:, e], n_parts) for e in range(9)],
                       1).reshape(n_parts, 3, 3)
    if split is not None:
        inertia = split.sum(inertia)
    return RigidModes(cover_part, xy, center, size, tuple(names), inertia)


def element_mode_matrix(modes: RigidModes, covers: np.ndarray, K: np.ndarray) -> np.ndarray:
    """Sum over elements of R_e^T K_e R_e (3 nparts, 3 nparts), elements on covers (m, k)
    with matrices K (m, 2k, 2k) (dofs x, y per cover)."""
    P = modes.n_parts
    M = np.zeros((P * P, 9))
    m, k = covers.shape
    if m == 0:
        return np.zeros((3 * P, 3 * P))
    part = modes.cover_part[covers]
    phi = modes.values(covers.ravel()).reshape(m, 2 * k, 3)
    # slots that lie in one part in every element (a contact pair: its two pieces' covers)
    # are taken together: a few batched products, never a loop over elements
    h = k // 2
    paired = (k % 2 == 0 and (part[:, :h] == part[:, :1]).all()
              and (part[:, h:] == part[:, h:h + 1]).all())
    groups = [(0, h), (h, k)] if paired else [(a, a + 1) for a in range(k)]
    for a0, a1 in groups:
        da = slice(2 * a0, 2 * a1)
        for b0, b1 in groups:
            db = slice(2 * b0, 2 * b1)
            blk = np.matmul(phi[:, da].transpose(0, 2, 1), K[:, da, db] @ phi[:, db])
            key = part[:, a0] * P + part[:, b0]
            for e in range(9):
                M[:, e] += np.bincount(key, blk.reshape(m, 9)[:, e], P * P)
    return M.reshape(P, P, 3, 3).transpose(0, 2, 1, 3).reshape(3 * P, 3 * P)


def free_motions(M: np.ndarray, scale: np.ndarray) -> np.ndarray:
    """Generalized motions (3 nparts, k) that M (3 nparts, 3 nparts) does not resist: the
    eigenvectors of M / sqrt(scale scale^T) below FREE_TOL, ``scale`` (3 nparts,) each motion's
    bulk stiffness scale (R^T diag(K) R). Found per cluster of parts that M couples (contact), so
    that each motion involves one cluster only; each column is scaled so that no cover moves by
    more than about 1 (the largest |t| + |theta L| of a part is 1)."""
    P = len(scale) // 3
    s = np.sqrt(np.maximum(scale, np.finfo(float).tiny))
    Ms = M / s[:, None] / s[None, :]
    Ms = 0.5 * (Ms + Ms.T)
    coupled = np.abs(Ms.reshape(P, 3, P, 3)).max(axis=(1, 3)) > 0
    _, cluster = connected_components(*np.nonzero(coupled), P)
    columns = []
    for c in np.unique(cluster):
        dofs = (3 * np.flatnonzero(cluster == c)[:, None] + np.arange(3)).ravel()
        w, Q = np.linalg.eigh(Ms[np.ix_(dofs, dofs)])
        for q in Q[:, w < FREE_TOL].T:
            v = np.zeros(3 * P)
            v[dofs] = q / s[dofs]
            columns.append(v / np.abs(v.reshape(P, 3)).sum(axis=1).max())
    return np.array(columns).T.reshape(3 * P, len(columns))


def describe_free(modes: RigidModes, V: np.ndarray) -> list[str]:
    """Plain words for the free motions V (3 nparts, k) from ``free_motions``: a part with all
    three free "is held by nothing", one free in both translations "is free to move in x and
    y"; any other motion as ``describe`` says it."""
    parts = [tuple(np.flatnonzero(np.abs(v.reshape(-1, 3)).sum(axis=1) > 1e-9)) for v in V.T]
    out = []
    for who in dict.fromkeys(parts):
        cols = V[:, [k for k, p in enumerate(parts) if p == who]]
        if len(who) == 1:
            block = cols[3 * who[0]:3 * who[0] + 3]
            rank = np.linalg.matrix_rank(block, tol=1e-9)
            if rank == 3:
                out.append(f"{modes.names[who[0]]} is held by nothing (free to move in x and y "
                           "and to rotate)")
                continue
            if rank == 2 and abs(np.linalg.svd(block)[0][2, 2]) > 1 - 1e-9:
                out.append(f"{modes.names[who[0]]} is free to move in x and y")
                continue
        out += [describe(modes, v, driven=False) for v in cols.T]
    return out


def _g(x: float) -> str:
    return f"{x:.4g}" if abs(x) > 1e-12 else "0"


def describe(modes: RigidModes, v: np.ndarray, driven: bool) -> str:
    """Plain words for the generalized motion v (3 nparts,): who moves and how ("body 'block'
    slides along (0.866, -0.5)", "body 'domain' is free to move in x", "... rotates about
    (x, y)"). ``driven``: v points the way the load pushes."""
    v3 = v.reshape(-1, 3)
    amp = np.abs(v3).sum(axis=1)
    moving = np.flatnonzero(amp > 1e-6 * amp.max())
    # each part's motion as (translation at the origin T, angle omega)
    omega = v3[moving, 2] / modes.size[moving]
    c = modes.center[moving]
    T = v3[moving, :2] - omega[:, None] * np.stack([-c[:, 1], c[:, 0]], 1)
    L = modes.size[moving].max()
    ref = np.abs(T).max() + np.abs(omega).max() * (L + np.abs(c).max())
    together = (np.abs(T - T[0]).max() + np.abs(omega - omega[0]).max() * L) <= 1e-6 * ref
    names = [modes.names[p] for p in moving]
    many = len(moving) > 1
    if not many:
        who = names[0]
    elif together:
        who = "bodies " + ", ".join(n.removeprefix("body ") for n in names[:-1]) + \
            " and " + names[-1].removeprefix("body ") + " together"
    else:
        return "; ".join(describe(modes, _only(v, p), driven) for p in moving) + \
            " (relative to each other)"
    T, w = T[0], float(omega[0])
    # the motion of the centre of the moving set decides translation or rotation
    x0 = c.mean(axis=0)
    t = T + w * np.array([-x0[1], x0[0]])
    if abs(w) * L <= 1e-6 * np.linalg.norm(t):
        d = t / np.linalg.norm(t)
        if not driven and (d[0] < -1e-12 or (abs(d[0]) <= 1e-12 and d[1] < 0)):
            d = -d
        for k, axis in enumerate("xy"):
            if abs(d[1 - k]) <= 1e-9:
                push = f" (pushed towards {'+' if d[k] > 0 else '-'}{axis})" if driven else ""
                return f"{who} {'are' if many else 'is'} free to move in {axis}{push}"
        return f"{who} slide{'' if many else 's'} along ({_g(d[0])}, {_g(d[1])})"
    centre = np.array([-T[1], T[0]]) / w
    sense = (" counter-clockwise" if w > 0 else " clockwise") if driven else ""
    return f"{who} rotate{'' if many else 's'}{sense} about ({_g(centre[0])}, {_g(centre[1])})"


def _only(v: np.ndarray, p: int) -> np.ndarray:
    out = np.zeros_like(v)
    out[3 * p:3 * p + 3] = v[3 * p:3 * p + 3]
    return out


def cut_off_parts(disc, fixes: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """(cut_off, held), bool (nparts,): every part but the largest (by area) is cut off; held:
    its pieces carry support edges that fix x and y between them (``fixes``: each support's
    "x", "y" or "xy"), so no rigid motion is left to it. A part cut off and not held is a free
    mass. Over every rank when the geometry is shared (``disc.split``)."""
    split = getattr(disc, "split", None)
    n_parts = disc.n_parts()
    labels = disc.piece_parts()
    own = slice(None) if split is None else split.owned
    area = np.bincount(labels[own], weights=disc.pieces.area[own], minlength=n_parts)
    has = np.zeros((n_parts, 2), np.int64)
    for edges, fix in zip(disc.supports, fixes):
        parts = labels[edges.piece]
        has[parts, 0] |= "x" in fix
        has[parts, 1] |= "y" in fix
    if split is not None:
        area, has = split.sum(area), split.sum(has)
    cut_off = np.arange(n_parts) != np.argmax(area) if n_parts else np.zeros(0, bool)
    return cut_off, (has > 0).all(axis=1)


def body_parts(disc, n_bodies: int) -> np.ndarray:
    """(n_bodies,) how many parts each body is in: a cut's own count, where the parts of the
    material (``disc.n_parts()``) count the bodies left whole too. Over every rank when the
    geometry is shared (``disc.split``)."""
    split = getattr(disc, "split", None)
    if split is not None:
        part_body = split.part_body
    else:
        part_body = np.zeros(disc.n_parts(), dtype=np.int64)
        part_body[disc.piece_parts()] = disc.pieces.body
    return np.bincount(part_body, minlength=n_bodies)

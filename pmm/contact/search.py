"""Contact search between moving parts: sample points of the boundaries against the edges of
the other parts, at the current positions (numpy and a tree query, never all pairs).

A part is a connected set of pieces (joined through shared covers): a body, or a piece of one
that a crack cut off. Its boundary is the body-boundary edges and the crack faces of its
pieces. The body-boundary edges are cut at the ends of the contacts between bodies as the
static stage's points cut them (pmm.contact.points.body_edges), and every part and every
crack face is sampled at its 2 Gauss points (the weights are then exact, so a flat contact
passes the penalty patch): at the start the pairs between bodies are the static points, with
their weights, also where an edge reaches past a block's corner, so a static equilibrium
starts in balance. DDA's vertex-to-edge test is done with these points against the edges of
the other parts. Points and edges move with their pieces: a point's
current position is its reference position plus the interpolation of its piece's three cover
displacements (the affine image of the reference piece).

A point and an edge are a pair when they face each other (their outward normals opposed), the
point's projection falls on the edge, and the signed distance along the edge's outward normal
lies within ``reach`` (a penetration counts, down to ``-reach``). Each point keeps its nearest
edge. The candidates come from a tree query (shapely's STRtree) of the points around the edges'
midpoints within ``reach`` plus the longest half edge.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..discretize import Discretization
from ..fem.edges import Edges
from ..fem.supports import GAUSS_T
from ..geometry.grid import barycentric
from ..graphs import connected_components
from ..problem import Problem
from .points import body_edges, gauss_points

#: facing: the two outward normals make at least this angle's cosine, negated
FACING = 0.5
#: a projection may fall this fraction of the edge beyond its ends (corners)
END_SLACK = 1e-6


def part_labels(disc: Discretization) -> np.ndarray:
    """Part of each piece (pieces joined through shared covers), 0..nparts-1."""
    pc = disc.covers.piece_covers
    n = len(pc)
    _, label = connected_components(np.repeat(np.arange(n), 3), n + pc.ravel(),
                                    n + disc.covers.n)
    _, part = np.unique(label[:n], return_inverse=True)
    return part


@dataclass(frozen=True)
class Boundary:
    """The parts' boundary edges and their sample points, in the reference configuration."""

    edge_piece: np.ndarray      # (e,)
    edge_X: np.ndarray          # (e, 2, 2) reference end points (piece on the left)
    edge_phi: np.ndarray        # (e, 2, 3) shape values of the piece's triangle at the ends
    edge_part: np.ndarray       # (e,)
    edge_crack: np.ndarray      # (e,) crack index of a crack face, -1 on a body boundary
    piece: np.ndarray           # (s,) piece of each sample point
    X: np.ndarray               # (s, 2)
    phi: np.ndarray             # (s, 3)
    weight: np.ndarray          # (s,) length the point stands for
    part: np.ndarray            # (s,)
    edge: np.ndarray            # (s,) the edge it samples

    def __len__(self) -> int:
        return len(self.piece)


def boundary(problem: Problem, disc: Discretization) -> Boundary:
    """Body-boundary edges (cut at the contacts' ends, pmm.contact.points.body_edges) and
    crack faces of every piece, with their Gauss points."""
    outer, _ = body_edges(problem, disc)
    faces = disc.faces.subset(disc.faces.length > 0)
    crack = disc.face_crack[disc.faces.length > 0]
    e = Edges.concat([outer, faces])
    e_crack = np.concatenate([np.full(len(outer.piece), -1), crack]).astype(np.int64)
    part = part_labels(disc)
    tri = disc.grid.triangle_xy(disc.pieces.tri[e.piece])
    phi = np.stack([barycentric(tri, e.xy[:, 0]), barycentric(tri, e.xy[:, 1])], axis=1)
    X, s_edge, w = gauss_points(e)
    t = np.repeat(np.asarray(GAUSS_T, float), len(e.piece))
    s_phi = (1 - t)[:, None] * phi[s_edge, 0] + t[:, None] * phi[s_edge, 1]
    return Boundary(e.piece, e.xy, phi, part[e.piece], e_crack, e.piece[s_edge], X, s_phi, w,
                    part[e.piece[s_edge]], s_edge)


@dataclass(frozen=True)
class Pairs:
    """Sample points facing an edge of another part, at the current positions."""

    sample: np.ndarray          # (m,) sample point ids
    edge: np.ndarray            # (m,) edge ids
    t: np.ndarray               # (m,) position of the foot on the edge, 0..1
    x: np.ndarray               # (m, 2) current position of the sample point
    normal: np.ndarray          # (m, 2) unit, from the point's part into the edge's part
    gap: np.ndarray             # (m,) signed distance, negative when the point penetrates

    def __len__(self) -> int:
        return len(self.sample)


def current_edges(b: Boundary, cover_u: np.ndarray, piece_covers: np.ndarray) -> np.ndarray:
    """(e, 2, 2) current end points of the boundary edges, from cover displacements (n, 2)."""
    u = cover_u[piece_covers[b.edge_piece]]                    # (e, 3, 2)
    return b.edge_X + np.einsum("eak,ekc->eac", b.edge_phi, u)


def current_points(b: Boundary, cover_u: np.ndarray, piece_covers: np.ndarray) -> np.ndarray:
    u = cover_u[piece_covers[b.piece]]
    return b.X + np.einsum("sk,skc->sc", b.phi, u)


def find_pairs(b: Boundary, cover_u: np.ndarray, piece_covers: np.ndarray,
               reach: float) -> Pairs:
    """Each sample point's nearest facing edge of another part within ``reach``."""
    xe = current_edges(b, cover_u, piece_covers)
    xs = current_points(b, cover_u, piece_covers)
    d = xe[:, 1] - xe[:, 0]
    length = np.linalg.norm(d, axis=1)
    n_edge = np.stack([d[:, 1], -d[:, 0]], -1) / length[:, None]        # outward
    n_point = n_edge[b.edge]
    mid = 0.5 * (xe[:, 0] + xe[:, 1])
    radius = reach + 0.5 * float(length.max(initial=0.0))
    if len(xs) == 0:
        return _none()
    i, j = within(xs, mid, radius)
    ok = b.part[i] != b.edge_part[j]
    ok &= np.einsum("mk,mk->m", n_point[i], n_edge[j]) < -FACING
    i, j = i[ok], j[ok]
    rel = xs[i] - xe[j, 0]
    t = np.einsum("mk,mk->m", rel, d[j]) / length[j] ** 2
    gap = np.einsum("mk,mk->m", rel, n_edge[j])
    ok = (t >= -END_SLACK) & (t <= 1 + END_SLACK) & (gap < reach) & (gap > -reach)
    i, j, t, gap = i[ok], j[ok], np.clip(t[ok], 0.0, 1.0), gap[ok]
    order = np.lexsort((np.abs(gap), i))
    first = np.ones(len(order), dtype=bool)
    first[1:] = i[order][1:] != i[order][:-1]
    k = order[first]
    return Pairs(i[k], j[k], t[k], xs[i[k]], -n_edge[j[k]], gap[k])


def within(a: np.ndarray, b: np.ndarray, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """The pairs (i, j) of points a[i], b[j] ((n, 2), (m, 2)) at most ``radius`` apart, ordered
    by i then j (a tree query: shapely's STRtree, not scipy.spatial, which would load
    scipy.linalg too, 17 MiB of every process)."""
    if len(a) == 0 or len(b) == 0:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    tree = shapely.STRtree(shapely.points(b))
    i, j = tree.query(shapely.points(a), predicate="dwithin", distance=radius)
    order = np.lexsort((j, i))
    return i[order].astype(np.int64), j[order].astype(np.int64)


def _none() -> Pairs:
    z = np.zeros(0)
    return Pairs(z.astype(np.int64), z.astype(np.int64), z, np.zeros((0, 2)), np.zeros((0, 2)), z)

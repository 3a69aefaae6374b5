"""What one step writes: the rank's pieces with their fields, the cracks, the probe values."""

from __future__ import annotations

import numpy as np
import shapely

from .discretize import Discretization
from .fem.elasticity import von_mises
from .fields import displacement_at, piece_at, piece_stress
from .geometry.covers import part_labels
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
    xy, local_off = _ring_vertices(disc, owned)
    pu = sol.piece_u()
    u = _vertex_displacement(disc, owned, pu, xy, local_off)
    D = problem.D()
    stress = _batched(sol.stress if hasattr(sol, "stress")       # with a rotation correction
                      else lambda p, q: piece_stress(disc, D, p, q), owned, pu)
    del pu
    nu = np.array([m.poisson for m in problem.materials])[disc.material[owned]]
    return PolyData(
        points=xy, offsets=local_off,
        point_data={"displacement": u},
        cell_data={"stress": stress, "von_mises": von_mises(stress, nu, problem.plane),
                   "body": disc.pieces.body[owned].astype(np.int32),
                   "material": disc.material[owned].astype(np.int32),
                   "part": disc.piece_parts()[owned].astype(np.int32)})


#: pieces per batch when the fields of a step are found: bounds the temporaries (the shape
#: values, strain matrices and cover values per vertex) to a few MiB at any model size
FIELD_BATCH = 1 << 15


def _ring_vertices(disc: Discretization, owned: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(points, offsets) of the outer rings of the pieces ``owned``, each with its own copy of
    its vertices (no copy when they are every piece, in order)."""
    pts, offsets = disc.pieces.outer_rings()
    counts = np.diff(offsets)[owned]
    local_off = np.concatenate([[0], np.cumsum(counts)])
    if len(owned) == len(disc.pieces) and np.array_equal(owned, np.arange(len(owned))):
        return pts, local_off
    idx = np.repeat(offsets[:-1][owned] - local_off[:-1], counts) + np.arange(local_off[-1])
    return pts[idx], local_off


def _vertex_displacement(disc: Discretization, owned: np.ndarray, pu: np.ndarray,
                         xy: np.ndarray, local_off: np.ndarray) -> np.ndarray:
    """Displacement (nvertices, 2) at the ring vertices xy of the pieces ``owned`` (cover
    values pu), FIELD_BATCH pieces at a time."""
    u = np.empty((len(xy), 2))
    for a in range(0, len(owned), FIELD_BATCH):
        b = min(a + FIELD_BATCH, len(owned))
        v0, v1 = local_off[a], local_off[b]
        vp = np.repeat(np.arange(a, b), np.diff(local_off[a:b + 1]))
        u[v0:v1] = displacement_at(disc, owned[vp], pu[vp], xy[v0:v1])
    return u


def _batched(field, owned: np.ndarray, pu: np.ndarray) -> np.ndarray:
    """field(pieces, piece_u) (per piece, rows independent) FIELD_BATCH pieces at a time."""
    if len(owned) <= FIELD_BATCH:
        return field(owned, pu)
    return np.concatenate([field(owned[a:a + FIELD_BATCH], pu[a:a + FIELD_BATCH])
                           for a in range(0, len(owned), FIELD_BATCH)])


def source_pieces(old: Discretization, new: Discretization) -> np.ndarray:
    """For each piece of ``new`` (after cracks grew), the piece of ``old`` that holds it: the
    old piece of the same triangle that contains the new piece's representative point (a new
    piece is a part of exactly one old piece)."""
    old_order = np.argsort(old.pieces.tri, kind="stable")
    old_tri = old.pieces.tri[old_order]
    lo = np.searchsorted(old_tri, new.pieces.tri, side="left")
    hi = np.searchsorted(old_tri, new.pieces.tri, side="right")
    src = old_order[np.minimum(lo, len(old_order) - 1)]
    many = np.flatnonzero(hi - lo > 1)
    if len(many):
        pts, offsets = new.pieces.outer_rings()
        polys = _polygons(pts, offsets, many)
        rep = shapely.get_coordinates(shapely.point_on_surface(polys))
        counts = hi[many] - lo[many]
        cand = old_order[np.repeat(lo[many], counts) + _ramp(counts)]
        opts, ooff = old.pieces.outer_rings()
        cand_polys = _polygons(opts, ooff, cand)
        inside = shapely.contains_xy(cand_polys, *np.repeat(rep, counts, axis=0).T)
        owner = np.repeat(np.arange(len(many)), counts)
        first = np.full(len(many), -1)
        hit = np.flatnonzero(inside)
        first[owner[hit][::-1]] = cand[hit][::-1]
        src[many] = np.where(first >= 0, first, src[many])
    return src


def carried_covers(old: Discretization, old_piece_u: np.ndarray,
                   new: Discretization) -> np.ndarray:
    """A solved state of ``old`` (``old_piece_u``: (npieces_old, 6) cover values of every old
    piece) carried onto ``new`` (after cracks grew, by one event or several: growth only
    subdivides pieces, so one carry equals the chain of carries through every re-cut): the
    displacement of every new cover (ncovers_new, 2). Each slot of a new piece takes its source piece's value at the same
    vertex (source_pieces): a kept cover keeps its value (as old_to_new maps it), a re-found
    one takes the value of the piece it was cut from, and every new piece shows its source
    piece's displacement field exactly (same triangle, same shape functions), but in the
    triangles round a crack tip's node, which change shape as the node moves with the tip
    (pmm.geometry.tipnodes): there it shows the old cover values on the new shape."""
    src = source_pieces(old, new)
    out = np.zeros((new.covers.n, 2))
    out[new.covers.piece_covers.ravel()] = old_piece_u[src].reshape(-1, 2)
    return out


def carried_fields(problem: Problem, disc: Discretization, cover_u: np.ndarray,
                   rank: int = 0, size: int = 1) -> PolyData:
    """The geometry of ``disc`` (a state that was not solved, e.g. just cut apart) with the
    fields of the cover displacements ``cover_u`` (ncovers, 2; carried_covers: the last solved
    state carried onto it); the rank's share of the pieces."""
    n = len(disc.pieces)
    owned = np.arange(n * rank // size, n * (rank + 1) // size)
    xy, local_off = _ring_vertices(disc, owned)
    pu = cover_u[disc.covers.piece_covers[owned]].reshape(-1, 6)
    u = _vertex_displacement(disc, owned, pu, xy, local_off)
    D = problem.D()
    stress = _batched(lambda p, q: piece_stress(disc, D, p, q), owned, pu)
    nu = np.array([m.poisson for m in problem.materials])[disc.material[owned]]
    return PolyData(
        points=xy, offsets=local_off, point_data={"displacement": u},
        cell_data={"stress": stress, "von_mises": von_mises(stress, nu, problem.plane),
                   "body": disc.pieces.body[owned].astype(np.int32),
                   "material": disc.material[owned].astype(np.int32),
                   "part": part_labels(disc.covers)[owned].astype(np.int32)})


def _polygons(pts: np.ndarray, offsets: np.ndarray, which: np.ndarray) -> np.ndarray:
    """Shapely polygons of the rings ``which`` of (pts, offsets)."""
    counts = offsets[which + 1] - offsets[which]
    idx = np.repeat(offsets[which], counts) + _ramp(counts)
    rings = shapely.linearrings(pts[idx], indices=np.repeat(np.arange(len(which)), counts))
    return shapely.polygons(rings)


def _ramp(counts: np.ndarray) -> np.ndarray:
    return np.arange(int(counts.sum())) - np.repeat(np.cumsum(counts) - counts, counts)


def crack_faces(problem: Problem, contact, rank: int, disc: Discretization | None = None,
                carried: np.ndarray | None = None) -> PolyData:
    """Contact faces (on rank 0): one short segment per contact point, on a crack (its index)
    or between bodies (crack -1), with its state (0 open, 1 stick, 2 slip), water pressure,
    normal gap and contact stresses, and point data ``displacement`` (the mean of the two
    faces, from ``disc``: a warped segment runs down the middle of an opened gap); without a contact result (a state that was not solved), the crack
    polylines with zero fields, and with ``carried`` (the cover displacements of ``disc``,
    carried_covers) the displacement of the last solved state."""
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
        u = np.zeros((len(xy), 2))
        if carried is not None:
            u = _mid_gap_displacement(
                disc, carried[disc.covers.piece_covers].reshape(-1, 6), pts, problem.h)
    else:
        from .contact.iteration import face_pressure
        p = contact.points
        on = np.ones(len(p), dtype=bool)        # crack faces, and body interfaces (crack -1)
        half = 0.5 * (p.weight[on])[:, None] * p.tangent[on]
        xy = np.stack([p.xy[on] - half, p.xy[on] + half], axis=1).reshape(-1, 2)
        offsets = np.arange(0, 2 * on.sum() + 1, 2)
        crack = p.crack[on].astype(np.int32)
        from .fracture.faces import spring_tractions
        g_n = np.einsum("mk,mk->m", contact.jump[on], p.normal[on])
        state = contact.state[on]
        sigma_n, tau_b = spring_tractions(contact)
        sigma_n = sigma_n[on]
        tau = -tau_b[on]        # the shear stress carried, signed like the tangential gap g_t
        fields = {"state": state.astype(np.int32), "water_pressure": face_pressure(problem, p)[on],
                  "gap_normal": g_n, "sigma_n": sigma_n, "tau": tau}
        u = np.zeros((len(xy), 2))
        all_u = getattr(contact.solution, "all_cover_u", None)
        if disc is not None and all_u is not None:      # the mean of the two faces: mid-gap
            u = 0.5 * sum(
                displacement_at(disc, piece, all_u[disc.covers.piece_covers[piece]].reshape(-1, 6),
                                xy)
                for piece in (np.repeat(p.piece_a[on], 2), np.repeat(p.piece_b[on], 2)))
    return PolyData(points=xy, offsets=offsets, point_data={"displacement": u},
                    cell_data={"crack": crack, **fields})


def _mid_gap_displacement(disc: Discretization, piece_u: np.ndarray,
                          lines: list[np.ndarray], h: float) -> np.ndarray:
    """Displacement of the crack polylines' vertices in the last solved state: the mean of the
    two faces (points just either side), so that a drawn crack runs down the middle of its gap;
    one side where the other has no material (the crack's mouth at a free surface)."""
    out = []
    for line in lines:                                     # a few cracks, a few vertices each
        d = np.gradient(line, axis=0)
        n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.linalg.norm(d, axis=1)[:, None]
        sides = []
        for sign in (1.0, -1.0):
            p = line + sign * 0.05 * h * n
            k = np.array([piece_at(disc, q) for q in p])
            u = np.full((len(p), 2), np.nan)
            ok = k >= 0
            u[ok] = displacement_at(disc, k[ok], piece_u[k[ok]], p[ok])
            sides.append(u)
        u = np.nanmean(np.stack(sides), axis=0)
        out.append(np.nan_to_num(u))
    return np.concatenate(out)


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


def carried_probe_values(problem: Problem, disc: Discretization, cover_u: np.ndarray | None,
                         points: list[np.ndarray]) -> list[dict | None]:
    """Displacement and stress at each probe of a state that was not solved: the cover
    displacements ``cover_u`` (ncovers, 2, every cover; carried_covers: the last solved state
    carried onto ``disc``), as carried_fields shows them; None values without one (the
    step is written with zero fields). The same on every rank."""
    out: list[dict | None] = []
    D = problem.D()
    for p in points:
        k = piece_at(disc, p)
        if k < 0:
            out.append(None)
            continue
        if cover_u is None:
            out.append({"displacement": None, "stress": None})
            continue
        pu = cover_u[disc.covers.piece_covers[[k]]].reshape(-1, 6)
        u = displacement_at(disc, np.array([k]), pu, np.asarray(p, float)[None])[0]
        out.append({"displacement": u.tolist(),
                    "stress": piece_stress(disc, D, np.array([k]), pu)[0].tolist()})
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
                               "material": disc.material[owned].astype(np.int32),
                               "part": part_labels(disc.covers)[owned].astype(np.int32)})


def held_parts(disc: Discretization, fixes: list[str], n_parts: int) -> np.ndarray:
    """Which parts (bool, (n_parts,)) the supports hold in both directions: pieces of the
    part carry support edges that fix x and y between them (``fixes``: each support's "x",
    "y" or "xy"). Such a part is no free mass, whatever the cracks cut."""
    from .mechanisms import cut_off_parts
    return cut_off_parts(disc, fixes)[1][:n_parts]


def detached_outlines(disc: Discretization,
                      fixes: list[str] | None = None) -> list[np.ndarray]:
    """Outer rings (counter-clockwise, unclosed) of every separate part but the largest and
    those the supports hold (``fixes``, see held_parts): the masses a crack path cut off."""
    labels = part_labels(disc.covers)
    if len(labels) == 0 or labels.max() == 0:
        return []
    area = np.bincount(labels, weights=disc.pieces.area)
    held = (held_parts(disc, fixes, len(area)) if fixes is not None
            else np.zeros(len(area), bool))
    pts, offsets = disc.pieces.outer_rings()
    polys = _polygons(pts, offsets, np.arange(len(labels)))
    out = []
    for part in np.flatnonzero((np.arange(len(area)) != np.argmax(area)) & ~held):
        merged = shapely.union_all(shapely.buffer(polys[labels == part], 1e-9 * disc.grid.h))
        if merged.geom_type != "Polygon":
            merged = max(merged.geoms, key=lambda g: g.area)
        ring = shapely.get_coordinates(shapely.orient_polygons(merged).exterior)[:-1]
        out.append(ring)
    return out

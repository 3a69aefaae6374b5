"""The open-close iteration's start after a growth event or a water rise: each contact point
that the last solve had too (the same place, normal and crack) starts in the state that solve
settled in; a new point (on a new segment, or where a re-cut moved it) in the state of the
nearest old point of its crack, and closed when its crack had none (between bodies too).

Starting every point closed makes the iteration open the faces again from scratch at every
step: a DCB's faces open from the mouth inwards a few points per iteration (18 iterations a
solve), and a plate cut through to its holes, hanging on its ligaments, took 60, beyond the
default 30. Carried over, the faces that stood open stay open; a new segment starting
closed behind an open crack instead took 5-18 iterations a step where all closed took 3 (the
plate on its symmetric grid): it starts as its crack's faces next to it.

A point whose bond parted (pmm.contact.iteration: it opened and closed PARTING_TURNS times)
stays parted for the rest of the static stage (``carried_parted``): a bond that has broken does
not heal when the water rises or the crack grows, and parting it again at every level cost the
slope 19-22 iterations a level.
"""

from __future__ import annotations

import numpy as np
import shapely

from .law import STICK
from .points import ContactPoints

#: points closer than this fraction of h (and with the same normal) are the same point
SAME_POINT = 1e-7


def carried_states(old: ContactPoints, old_state: np.ndarray, old_sign: np.ndarray,
                   new: ContactPoints, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(state, slip sign) of the ``new`` points: the old point's at the same place, else the
    nearest old point's on the same crack, else closed (STICK, no slip direction)."""
    state = np.full(len(new), STICK, dtype=np.int8)
    sign = np.zeros(len(new))
    source, _ = _sources(old, new, h)
    found = source >= 0
    state[found] = old_state[source[found]]
    sign[found] = old_sign[source[found]]
    return state, sign


def carried_parted(old: ContactPoints, old_parted: np.ndarray, new: ContactPoints,
                   h: float) -> np.ndarray:
    """(m,) bool: the ``new`` points whose bond parted in an earlier solve (a broken bond does
    not heal): the old point at the same place was parted, or, where a re-cut moved the
    point, the nearest old point of its crack was and the new point lies on that point's own
    piece of face (along its line, facing the same way, within half the length it stood
    for). A point on a new segment is new face: bonded."""
    parted = np.zeros(len(new), dtype=bool)
    source, same = _sources(old, new, h)
    found = source >= 0
    parted[same] = old_parted[source[same]]
    moved = np.flatnonzero(found & ~same)
    if len(moved):
        k = source[moved]
        d = new.xy[moved] - old.xy[k]
        along = np.abs(np.einsum("mk,mk->m", d, old.tangent[k]))
        across = np.abs(np.einsum("mk,mk->m", d, old.normal[k]))
        facing = np.einsum("mk,mk->m", new.normal[moved], old.normal[k]) > 1.0 - ON_FACE
        on_face = (along <= 0.5 * old.weight[k]) & (across <= ON_FACE * h) & facing
        parted[moved] = old_parted[k] & on_face
    return parted


#: a moved point within this fraction of h of an old point's face line (and its normal within
#: this of the old one's) lies on that face
ON_FACE = 1e-6


def _sources(old: ContactPoints, new: ContactPoints, h: float) -> tuple[np.ndarray, np.ndarray]:
    """(source (m,), same (m,)): the old point each new one takes its state from (-1: none),
    and whether it is the same point (same place, normal and crack) rather than the nearest
    old point of its crack."""
    source = np.full(len(new), -1, dtype=np.int64)
    if len(old) == 0 or len(new) == 0:
        return source, source >= 0
    keys = np.concatenate([_keys(old, h), _keys(new, h)])
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    first_row = first[inverse[len(old):]]       # the first row with the new point's key
    same = first_row < len(old)
    source[same] = first_row[same]
    for c in np.unique(new.crack[~same & (new.crack >= 0)]):   # a few cracks
        mine = np.flatnonzero(old.crack == c)
        if len(mine) == 0:
            continue
        want = np.flatnonzero(~same & (new.crack == c))
        source[want] = mine[nearest(old.xy[mine], new.xy[want])]
    return source, same


def nearest(points: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """(q,) index of the nearest of ``points`` (n, 2) to each of ``queries`` (q, 2), the lowest
    index among equally near ones (shapely's STRtree: scipy.spatial would load scipy.linalg)."""
    tree = shapely.STRtree(shapely.points(points))
    q, k = tree.query_nearest(shapely.points(queries), all_matches=True)
    order = np.lexsort((k, q))
    q, k = q[order], k[order]
    first = np.ones(len(q), bool)
    first[1:] = q[1:] != q[:-1]
    out = np.empty(len(queries), np.int64)
    out[q[first]] = k[first]
    return out


def _keys(points: ContactPoints, h: float) -> np.ndarray:
    """Integer rows (x, y, normal x, normal y, crack) that equal for the same point."""
    xy = np.round(points.xy / (SAME_POINT * h))
    n = np.round(points.normal * 1e6)
    return np.column_stack([xy, n, points.crack]).astype(np.int64)


def parted_samples(old: ContactPoints, old_parted: np.ndarray, xy: np.ndarray,
                   normal: np.ndarray, crack: np.ndarray, h: float) -> np.ndarray:
    """(s,) bool: the sample points (reference positions ``xy``, outward normals ``normal``,
    crack of their face, -1 on a body's boundary) of the dynamic stage's search
    (pmm.contact.search) that stand where a static contact point's bond parted: the nearest
    ``old`` point of the same crack is parted and the sample lies on the piece of face it
    stood for (along its line within half its length, across within ON_FACE h, its normal
    along the point's either way: the dynamic stage samples both faces of a crack, the
    static one faces a only). By the point's identity, as ``carried_parted``."""
    out = np.zeros(len(xy), dtype=bool)
    gone = np.flatnonzero(np.asarray(old_parted, dtype=bool))
    if len(gone) == 0 or len(xy) == 0:
        return out
    for c in np.unique(old.crack[gone]):            # a few cracks
        mine = np.flatnonzero(old.crack == c)
        want = np.flatnonzero(crack == c)
        if len(want) == 0:
            continue
        k = mine[nearest(old.xy[mine], xy[want])]
        d = xy[want] - old.xy[k]
        along = np.abs(np.einsum("mk,mk->m", d, old.tangent[k]))
        across = np.abs(np.einsum("mk,mk->m", d, old.normal[k]))
        facing = np.abs(np.einsum("mk,mk->m", normal[want], old.normal[k])) > 1.0 - ON_FACE
        on_face = (along <= 0.5 * old.weight[k] * (1.0 + ON_FACE)) & (across <= ON_FACE * h)
        out[want] = np.asarray(old_parted, dtype=bool)[k] & on_face & facing
    return out

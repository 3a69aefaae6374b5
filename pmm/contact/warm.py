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
"""

from __future__ import annotations

import numpy as np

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
    if len(old) == 0 or len(new) == 0:
        return state, sign
    keys = np.concatenate([_keys(old, h), _keys(new, h)])
    _, first, inverse = np.unique(keys, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    source = first[inverse[len(old):]]          # the first row with the new point's key
    found = source < len(old)
    for c in np.unique(new.crack[~found & (new.crack >= 0)]):
        mine = np.flatnonzero(old.crack == c)
        if len(mine) == 0:
            continue
        want = np.flatnonzero(~found & (new.crack == c))
        from scipy.spatial import cKDTree   # here: a run without contact never loads it

        _, k = cKDTree(old.xy[mine]).query(new.xy[want])
        source[want] = mine[k]
        found[want] = True
    state[found] = old_state[source[found]]
    sign[found] = old_sign[source[found]]
    return state, sign


def _keys(points: ContactPoints, h: float) -> np.ndarray:
    """Integer rows (x, y, normal x, normal y, crack) that equal for the same point."""
    xy = np.round(points.xy / (SAME_POINT * h))
    n = np.round(points.normal * 1e6)
    return np.column_stack([xy, n, points.crack]).astype(np.int64)

"""A body far from the origin (1e9 m, the largest coordinate a scene accepts) is cut and solved as
the same body at the origin: only the round-off of its input coordinates (1e-7 m there) differs.

Ring orientation used to be decided by the signed area of absolute coordinates, whose products
(1e18 m^2) swamp a piece's area in round-off: rings came out reversed, and with them the
outward normals of supports and loads.
"""

from __future__ import annotations

import numpy as np
import pytest

from pmm.discretize import discretize
from pmm.scene import COORDINATE_LIMIT
from pmm.verify import builders as B
from pmm.verify import exact

OFF = -COORDINATE_LIMIT          # the body spans [-1e9, -1e9 + 10] m: inside the limit
H = 0.5


def column(off: float):
    o = B.generic_origin(H)
    return B.column(H, corner=(off + 0.013, off + 0.017), origin=(off + o[0], off + o[1]))


def test_far_body_is_cut_as_at_the_origin():
    near, far = discretize(column(0.0)), discretize(column(OFF))
    assert np.array_equal(near.pieces.tri, far.pieces.tri)
    assert np.array_equal(near.covers.piece_covers, far.covers.piece_covers)
    assert np.array_equal(near.pieces.ring_start, far.pieces.ring_start)
    assert np.abs(far.pieces.ring_xy - OFF - near.pieces.ring_xy).max() < 1e-6
    for a, b in zip(near.supports, far.supports):
        assert np.abs(b.xy - OFF - a.xy).max() < 1e-6
        assert np.abs(b.normal - a.normal).max() < 1e-6


def test_far_column_settles_as_at_the_origin(solve):
    C = B.COLUMN
    ref = exact.column_settlement(C["gamma"], C["H"], C["E"], C["nu"])
    err = {}
    for off in (0.0, OFF):
        s = solve(column(off))
        top = B.column_top((off + 0.013, off + 0.017))
        err[off] = s.u_at([top])[0, 1] / ref - 1
    assert abs(err[0.0]) < 1e-4
    assert abs(err[OFF] - err[0.0]) < 1e-6, err

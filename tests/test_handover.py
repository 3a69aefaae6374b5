"""What the dynamic stage starts from after an unstable run of growth events: the first solve at
the final level carried onto the cut geometry. Growth only subdivides pieces, so carrying that
state once from its own discretization equals carrying it through every re-cut in turn, and
each piece of the final cut shows the displacement field the stable solve had there."""

from __future__ import annotations

import numpy as np
from petsc4py import PETSc

from pmm.discretize import discretize, rediscretize
from pmm.fields import displacement_at, piece_at
from pmm.snapshot import carried_covers
from pmm.solvers.static import solve_static
from test_recut import grow, plate


def test_one_carry_equals_the_chain_of_carries_through_every_recut():
    p = plate(0.25, np.array([[-3.0, 0.0], [-1.0, 0.0]]))
    d0 = discretize(p)
    sol = solve_static(p, d0, PETSc.COMM_SELF, gather_all=True)
    u0 = sol.all_piece_u(d0.covers.piece_covers)
    discs = [d0]
    for to in (np.array([0.4, 0.3]), np.array([1.9, 0.8]), np.array([3.1, 0.7])):
        p, seg = grow(p, to)
        d, _ = rediscretize(p, discs[-1], [seg])
        discs.append(d)
    chained = None
    for old, new in zip(discs[:-1], discs[1:]):
        piece_u = u0 if chained is None else chained[old.covers.piece_covers].reshape(-1, 6)
        chained = carried_covers(old, piece_u, new)
    final = discs[-1]
    direct = carried_covers(d0, u0, final)
    assert final.covers.n > d0.covers.n                  # the cuts made new covers
    assert np.array_equal(direct, chained)
    # the carried field is the stable solve's field: at points in pieces of the final cut
    rng = np.random.default_rng(3)
    pts = rng.uniform(-6.0, 6.0, size=(200, 2))
    new_k = np.array([piece_at(final, q) for q in pts])
    old_k = np.array([piece_at(d0, q) for q in pts])
    ok = (new_k >= 0) & (old_k >= 0)
    assert ok.sum() > 150
    # but in the triangles round a tip's node, which change shape as the node moves with the
    # tip (pmm.geometry.tipnodes): there the carried field is the old cover values' on them
    reshaped = np.unique(np.concatenate([d.grid.moved_triangles for d in discs]))
    ok &= ~np.isin(final.grid.locate(pts), reshaped)
    assert ok.sum() > 150
    carried_u = displacement_at(final, new_k[ok],
                                direct[final.covers.piece_covers[new_k[ok]]].reshape(-1, 6),
                                pts[ok])
    stable_u = displacement_at(d0, old_k[ok], u0[old_k[ok]], pts[ok])
    assert np.abs(carried_u - stable_u).max() <= 1e-12 * np.abs(stable_u).max()
    assert np.abs(stable_u).max() > 0

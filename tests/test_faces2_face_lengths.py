"""The crack-face output's segments stand for the contact points' weights (pmm.snapshot
crack_faces: one segment per point, its length the point's weight), and those weights are the
contact springs' own (pmm.contact.points: 2 Gauss points per face edge, each half the edge),
so the force sums balance exactly; but a point counts only where its partner across is found,
and an edge that reaches past the contact's end keeps or loses half its length at a time.

Measured: the 0.8 m block on the incline of tests/test_outside5_equilibrium.py, 77 points
summing to 0.79083 m (-1.15 %); its 1 m wall, 95 points summing to 1.00359 m (+0.36 %).
"""

from __future__ import annotations

import pytest

from runner import run_scene
import test_outside5_equilibrium as eq

pytest.importorskip("petsc4py")


def test_the_segment_forces_balance_the_block(tmp_path):
    s = run_scene(tmp_path, eq.incline(25.0, 35.0, 0.8, 0.4, 0.6), "inc")
    assert s["static"]["outcome"] == "stands"
    _, _, length, data = eq.faces(tmp_path / "out_inc", "inc")
    W = eq.GAMMA * 0.8 * 0.4
    assert float((data["sigma_n"] * length).sum()) == pytest.approx(W * 0.906307787, rel=1e-6)


@pytest.mark.xfail(strict=True, reason="measured: 0.79083 m of the 0.8 m base (the contact "
                   "points' weights, pmm.contact.points: a straddling edge's Gauss point keeps "
                   "or loses half the edge); a mean over the segments' length is 1.16 % high")
def test_the_segments_cover_the_base_of_the_block(tmp_path):
    run_scene(tmp_path, eq.incline(25.0, 35.0, 0.8, 0.4, 0.6), "inc")
    _, _, length, _ = eq.faces(tmp_path / "out_inc", "inc")
    assert length.sum() == pytest.approx(0.8, rel=1e-3)

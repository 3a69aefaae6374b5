"""The crack-face output's segments stand for the contact points' weights (pmm.snapshot
crack_faces: one segment per point, its length the point's weight), and those weights are the
contact springs' own (pmm.contact.points: 2 Gauss points per face edge, each half the edge),
so the force sums balance exactly. Between bodies an edge is sampled only on the part of it
that lies on the other body's boundary, so the weights add up to the length in contact.

Measured: the 0.8 m block on the incline of tests/test_outside5_equilibrium.py, 80 points
summing to 0.8 m to 4e-16 (before: 77 points, 0.79083 m, a straddling edge's Gauss point
keeping or losing half the edge); its 1 m wall, 96 points summing to 1 m (before 1.00359).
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


def test_the_segments_cover_the_base_of_the_block(tmp_path):
    run_scene(tmp_path, eq.incline(25.0, 35.0, 0.8, 0.4, 0.6), "inc")
    _, _, length, _ = eq.faces(tmp_path / "out_inc", "inc")
    assert length.sum() == pytest.approx(0.8, rel=1e-12)


def test_the_segments_cover_the_side_of_the_wall(tmp_path):
    run_scene(tmp_path, eq.wall(1.05 * eq.WALL_W), "wall")
    _, _, length, _ = eq.faces(tmp_path / "out_wall", "wall")
    assert length.sum() == pytest.approx(1.0, rel=1e-12)

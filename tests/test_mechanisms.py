"""Static equilibrium is proven, not assumed (pmm.mechanisms, pmm.solvers.static): free rigid
motions of bodies are found and named, driven ones fail the run, undriven ones are removed with
a warning; an ill-conditioned solve is told from a singular one; answers beyond small strain
are flagged. Through the command line, on one rank and, where it matters, on two."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pmm.discretize import discretize
from pmm.fem.elasticity import piece_strain
from pmm.mechanisms import (describe, describe_free, element_mode_matrix, free_motions,
                            rigid_modes)
from pmm.problem import Dirichlet, MaterialData, Problem, body_polygon
from runner import ROOT, run_cli  # noqa: E402

MPIRUN = pytest.mark.skipif(shutil.which("mpirun") is None, reason="needs mpirun")

HEAD = """
[scene]
name = "{name}"
[mesh]
size = {h}
[material]
young = {young}
poisson = 0.3
unit_weight = 2e4
"""
BLOCK_ON_BASE = """
[[bodies]]
name = "base"
boundary = {base}
[[bodies]]
name = "block"
boundary = {block}
[[supports]]
body = "base"
"""
ROLLERS = """
[domain]
boundary = [[0.03, 0.02], [6.03, 0.02], [6.03, 4.02], [0.03, 4.02]]
[[supports]]
side = "bottom"
fix = "y"
"""
OFF = '\n[analysis]\ndynamic = "off"\n'


def rotated(points, angle: float, origin=(0.01, 0.02)) -> str:
    c, s = np.cos(angle), np.sin(angle)
    pts = [[float(origin[0] + c * x - s * y), float(origin[1] + s * x + c * y)] for x, y in points]
    return json.dumps(pts)


def block_on_base(tilt: float = 0.0) -> str:
    return BLOCK_ON_BASE.format(base=rotated([(0, 0), (4, 0), (4, 1), (0, 1)], tilt),
                                block=rotated([(1, 1), (3, 1), (3, 2), (1, 2)], tilt))


def incline_block() -> str:
    """A 1 x 1 block on the 30 degree top of a base with a horizontal bottom."""
    a = np.radians(30.0)
    S, N = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    A, B = np.array([0.0, 0.5]), np.array([4.0, 0.5 + 4.0 * np.tan(a)])
    P0 = A + 0.5 * (B - A) - 0.5 * S
    base = [[0.0, 0.0], [4.0, 0.0], B.tolist(), A.tolist()]
    block = [P0.tolist(), (P0 + S).tolist(), (P0 + S + N).tolist(), (P0 + N).tolist()]
    return (BLOCK_ON_BASE.replace('body = "base"', 'side = "bottom"')
            .format(base=json.dumps(base), block=json.dumps(block))
            + "[joints]\nfriction_angle = 20.0\n")


SCENES = {
    "push": HEAD.format(name="push", h=0.25, young=1e7) + block_on_base()
    + '[[loads]]\nsegment = [[1.01, 1.02], [1.01, 2.02]]\ntraction = [1.0, 0.0]\n' + OFF,
    "rollers-push": HEAD.format(name="rollers", h=0.5, young=1e7) + ROLLERS
    + '[[loads]]\nside = "left"\ntraction = [1.0, 0.0]\n' + OFF,
    "tilted": HEAD.format(name="tilted", h=0.25, young=1e7) + block_on_base(1e-5) + OFF,
    "incline": HEAD.format(name="incline", h=0.25, young=1e7) + incline_block() + OFF,
    "group": HEAD.format(name="group", h=0.25, young=1e7)
    + block_on_base().replace('body = "base"', 'side = "bottom"\nfix = "y"')
    + '[[loads]]\nsegment = [[1.01, 1.02], [1.01, 2.02]]\ntraction = [1.0, 0.0]\n'
    + '[joints]\nfriction_angle = 30.0\n' + OFF,
}
MOTION = {
    "push": "body 'block' is free to move in x (pushed towards +x)",
    "rollers-push": "body 'domain' is free to move in x (pushed towards +x)",
    "tilted": "body 'block' slides along (-1, -1e-05)",
    "incline": "body 'block' slides along (-0.866, -0.5)",
    "group": "bodies 'base' and 'block' together are free to move in x (pushed towards +x)",
}


def run(tmp_path: Path, text: str, ranks: int = 1, name: str = "scene", quiet: bool = True):
    (tmp_path / f"{name}.toml").write_text(text)
    out = tmp_path / f"out-{name}-{ranks}"
    res = run_cli([f"{name}.toml", "--out", str(out)] + ["--quiet"] * quiet, tmp_path,
                  ranks=ranks)
    return res, json.loads((out / "summary.json").read_text())


# ----------------------------------------------------------------- the modes (numpy only)

def box(h: float = 0.5) -> Problem:
    body = body_polygon([(0.03, 0.02), (3.03, 0.02), (3.03, 2.02), (0.03, 2.02)])
    seg = np.array([[0, 0, 0.03, 0.02, 3.03, 0.02]], float)
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3)], dirichlet=[Dirichlet(seg, "y")],
                   body_names=("slab",))


def test_rigid_modes_have_no_strain():
    disc = discretize(box())
    modes = rigid_modes(disc, ("slab",))
    assert modes.n_parts == 1 and modes.names == ("body 'slab'",)
    vals = modes.values(disc.covers.piece_covers.ravel()).reshape(-1, 3, 2, 3)
    B = piece_strain(disc.grid, disc.pieces.tri)
    for j in range(3):
        strain = np.einsum("mij,mj->mi", B, vals[..., j].reshape(-1, 6))
        assert np.abs(strain).max() < 1e-12


def test_free_motions_and_their_names():
    disc = discretize(box())
    modes = rigid_modes(disc, ("slab",))
    # held in y along a line: y and rotation resisted, x free
    M = np.diag([0.0, 5.0, 3.0])
    V = free_motions(M, np.ones(3))
    assert V.shape == (3, 1)
    assert describe(modes, V[:, 0], driven=False) == "body 'slab' is free to move in x"
    assert describe(modes, -V[:, 0], driven=True).endswith("(pushed towards -x)")
    # a pure rotation about the part's centre
    v = np.array([0.0, 0.0, 1.0])
    x0 = modes.center[0]
    assert describe(modes, v, driven=True) == \
        f"body 'slab' rotates counter-clockwise about ({x0[0]:.4g}, {x0[1]:.4g})"
    v = np.array([np.cos(0.3), -np.sin(0.3), 0.0])
    assert describe(modes, v, driven=True) == "body 'slab' slides along (0.9553, -0.2955)"


def test_free_motions_found_per_body_and_named_together():
    """Two bodies that nothing couples: one held by nothing, one held in y and in rotation,
    one free in both translations; each motion involves one body only."""
    problem = box()
    other = body_polygon([(5.03, 0.02), (6.03, 0.02), (6.03, 1.02), (5.03, 1.02)])
    problem = Problem(h=0.5, bodies=[problem.bodies[0], other], body_material=np.array([0, 0]),
                      materials=problem.materials, body_names=("slab", "rock"))
    modes = rigid_modes(discretize(problem), problem.body_names)
    assert modes.names == ("body 'slab'", "body 'rock'")
    for held, said in [([0.0, 0.0, 0.0], "body 'rock' is held by nothing (free to move in x "
                                        "and y and to rotate)"),
                       ([0.0, 0.0, 2.0], "body 'rock' is free to move in x and y"),
                       ([0.0, 2.0, 2.0], "body 'rock' is free to move in x")]:
        M = np.diag([1.0, 1.0, 1.0] + held)
        V = free_motions(M, np.ones(6))
        assert V.shape[1] == 3 - np.count_nonzero(held)
        assert np.all(V[:3] == 0)
        assert describe_free(modes, V) == [said]


def test_element_mode_matrix_of_a_spring():
    """One x spring on one cover: only x translation and the rotation are resisted."""
    disc = discretize(box())
    modes = rigid_modes(disc)
    K = np.zeros((1, 2, 2))
    K[0, 0, 0] = 7.0
    M = element_mode_matrix(modes, np.array([[0]]), K)
    phi = modes.values(np.array([0]))[0]
    np.testing.assert_allclose(M, 7.0 * np.outer(phi[0], phi[0]))
    assert free_motions(M, np.full(3, 7.0)).shape[1] == 2


# ---------------------------------------------------------------- the command line, 1 rank

@pytest.mark.parametrize("case", list(SCENES))
def test_mechanism_fails_naming_the_motion(tmp_path, case):
    res, summary = run(tmp_path, SCENES[case])
    assert res.returncode == 1, res.stderr
    assert "Traceback" not in res.stderr
    assert summary["status"] == "failed"
    assert "no static equilibrium" in summary["error"]
    assert MOTION[case] in summary["error"], summary["error"]


def test_undriven_free_body_is_answered_with_a_warning(tmp_path):
    """Rollers in y only, no load along x: exit 0, the free x motion is named in a warning,
    and the answer has zero mean x displacement (deterministic)."""
    text = HEAD.format(name="free", h=0.5, young=1e7) + ROLLERS + OFF + \
        '[[probes]]\nname = "left"\npoint = [0.03, 2.0]\n[[probes]]\nname = "right"\n' \
        'point = [6.03, 2.0]\n'
    res, summary = run(tmp_path, text)
    assert res.returncode == 0, res.stderr
    assert summary["status"] == "completed"
    assert any("body 'domain' is free to move in x" in w for w in summary["warnings"])
    left = summary["probes"]["left"][0]["displacement"][0]
    right = summary["probes"]["right"][0]["displacement"][0]
    # Poisson: the sides move apart, symmetrically about zero mean motion
    assert left < 0 < right
    assert abs(left + right) < 0.05 * (right - left)


@pytest.mark.parametrize("case,motion", [
    ("group", "bodies 'base' and 'block' together are free to move in x"),
    ("push", "body 'block' is free to move in x")])
def test_undriven_free_motions_of_contact_are_named(tmp_path, case, motion):
    """Without the push: the block glued to its base by friction, both on y rollers, may move
    in x together; the frictionless block may slide on its fixed base. Both are answered."""
    text = SCENES[case].replace("traction = [1.0, 0.0]", "traction = [0.0, 0.0]")
    res, summary = run(tmp_path, text)
    assert res.returncode == 0, res.stderr
    assert [w for w in summary["warnings"] if "free to move" in w] == \
        [f"{motion}, and no load acts along it: its mean motion is set to zero"]


def test_held_body_has_no_warning(tmp_path):
    text = HEAD.format(name="held", h=0.5, young=1e7) + ROLLERS + \
        '[[supports]]\nside = "left"\nfix = "x"\n' + OFF
    res, summary = run(tmp_path, text)
    assert res.returncode == 0, res.stderr
    assert summary["warnings"] == []


CANTILEVER = HEAD.format(name="cantilever", h=0.05, young=1e13) + """
[domain]
boundary = [[0.0, 0.0], [100.0, 0.0], [100.0, 0.1], [0.0, 0.1]]
[[supports]]
side = "left"
[[probes]]
name = "tip"
point = [99.99, 0.05]
""" + OFF


def test_slender_cantilever_is_ill_conditioned_not_singular(tmp_path):
    """1:1000 under its weight: the relative residual of the direct solve (1.3e-3, measured)
    cannot pass 1e-4 in double precision, but it is at the round-off floor (backward error
    2e-17): accepted with a warning that says so. The tip deflection is that of a beam, less
    the locking of linear triangles two through the depth (measured 73% of q L^4 / 8 E' I)."""
    res, summary = run(tmp_path, CANTILEVER)
    assert res.returncode == 0, res.stderr
    assert any("ill-conditioned" in w and "round-off floor" in w for w in summary["warnings"])
    beam = 2e4 * 0.1 * 100.0 ** 4 / (8 * 1e13 / (1 - 0.09) * 0.1 ** 3 / 12)
    tip = -summary["probes"]["tip"][0]["displacement"][1]
    assert 0.6 * beam < tip < beam


def test_cantilever_too_slender_for_double_precision_fails_saying_so(tmp_path):
    res, summary = run(tmp_path, CANTILEVER.replace("size = 0.05", "size = 0.025"))
    assert res.returncode == 1
    assert "numerically singular" in summary["error"]
    assert "every rigid motion of every body is held" in summary["error"]


def test_large_strain_is_flagged(tmp_path):
    text = HEAD.format(name="soft", h=0.5, young=1.0) + ROLLERS + \
        '[[supports]]\nside = "left"\nfix = "x"\n' + OFF
    res, summary = run(tmp_path, text, quiet=False)     # --quiet prints no warning
    assert res.returncode == 0, res.stderr
    note = [w for w in summary["warnings"] if "small-strain" in w]
    assert len(note) == 1 and "largest strain" in note[0] and "body 'domain'" in note[0]
    assert "small-strain" in res.stdout + res.stderr       # the log says it too


# --------------------------------------------------------------- the command line, 2 ranks

@MPIRUN
@pytest.mark.parametrize("case", ["rollers-push", "incline"])
def test_mechanism_on_two_ranks_ends_every_rank(tmp_path, case):
    """Every rank decides alike (the rigid-motion test is reduced over the ranks) and ends
    with exit 1: no rank waits for another (measured 3-7 s in all, start-up included; a hang
    would run into the timeout)."""
    (tmp_path / "scene.toml").write_text(SCENES[case])
    cmd = ["mpirun", "-n", "2", sys.executable, "-m", "pmm", "scene.toml", "--out", "out",
           "--quiet"]
    res = subprocess.run(cmd, cwd=tmp_path, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 1
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert MOTION[case] in summary["error"]


@MPIRUN
def test_undriven_free_body_same_answer_on_two_ranks(tmp_path):
    text = HEAD.format(name="free", h=0.5, young=1e7) + ROLLERS + OFF + \
        '[[probes]]\nname = "corner"\npoint = [6.03, 4.02]\n'
    r1, s1 = run(tmp_path, text, ranks=1)
    r2, s2 = run(tmp_path, text, ranks=2)
    assert r1.returncode == 0 and r2.returncode == 0, r2.stderr
    u1 = np.array(s1["probes"]["corner"][0]["displacement"])
    u2 = np.array(s2["probes"]["corner"][0]["displacement"])
    assert np.abs(u1 - u2).max() <= 1e-8 * np.abs(u1).max()
    assert s1["warnings"] == s2["warnings"] and len(s1["warnings"]) == 1

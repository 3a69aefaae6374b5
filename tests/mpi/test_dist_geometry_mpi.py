"""Run with mpirun -n 2: geometry shared over the ranks (each rank cuts its window of the grid)
numbers the covers as one rank does and gives the one-rank answer to round-off."""

from __future__ import annotations

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.discretize import discretize  # noqa: E402
from pmm.problem import Dirichlet, MaterialData, Problem, body_polygon  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402
from pmm.verify.builders import column, segment  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")

H = 0.5
SQ3 = np.sqrt(3.0)


def sliver_parallelogram() -> Problem:
    """Sides along the grid's 60-degree lines, 1e-4 h off them: slivers and weak covers all the
    way up, so ghost-penalty pairs cross the ranks' boundary."""
    e, y0 = 1e-4 * H, 1e-3
    c = [(e + y0 / SQ3, y0), (e + y0 / SQ3 + 6.0, y0), (e + 12.0 / SQ3 + 6.0, 12.0),
         (e + 12.0 / SQ3, 12.0)]
    return Problem(h=H, bodies=[body_polygon(c)], body_material=np.array([0]),
                   materials=[MaterialData(2e7, 0.3, 2e4)], origin=(0.0, 0.0),
                   dirichlet=[Dirichlet(segment(c[0], c[1]), "xy")])


def two_bodies_with_hole() -> Problem:
    """A slope with a hole beside a block: two parts, rings with holes, supports on both."""
    slope = [(0, 0), (20, 0), (20, 3), (14, 3), (9, 12), (0, 12)]
    hole = [(3, 4), (5, 4), (5, 7), (3, 7)]
    block = [(21.5, 0), (25, 0), (25, 6), (21.5, 6)]
    seg = np.concatenate([segment(slope[0], slope[1], body=0), segment(block[0], block[1], body=1)])
    return Problem(h=H, bodies=[body_polygon(slope, [hole]), body_polygon(block)],
                   body_material=np.array([0, 0]), materials=[MaterialData(3e7, 0.25, 2.2e4)],
                   origin=(0.011, 0.023), dirichlet=[Dirichlet(seg, "xy")])


def _check(problem: Problem) -> None:
    apply_solver_options({})
    world = PETSc.COMM_WORLD
    comm = world.tompi4py()
    full = discretize(problem)
    shared = discretize(problem, comm)
    split = shared.split
    assert split is not None and split.n_pieces == len(full.pieces)
    assert comm.allreduce(len(split.owned)) == len(full.pieces)
    assert len(shared.pieces) < len(full.pieces)            # each rank holds its window only
    # the window's pieces are the whole build's pieces of its triangles, in the same order
    tri = shared.pieces.tri
    at = (np.searchsorted(full.pieces.tri, tri)
          + np.arange(len(tri)) - np.searchsorted(tri, tri))   # + place within the triangle
    assert np.array_equal(full.pieces.tri[at], shared.pieces.tri)
    assert np.array_equal(full.pieces.area[at], shared.pieces.area)
    # cover numbering as on one rank, for every slot the rank knows
    pc = shared.covers.piece_covers
    known = pc >= 0
    assert known[split.owned].all()
    assert np.array_equal(pc[known], full.covers.piece_covers[at][known])
    assert np.array_equal(shared.covers.node, full.covers.node)
    assert np.array_equal(shared.weak_cover, full.weak_cover)
    assert shared.n_parts() == full.n_parts()
    assert np.array_equal(shared.piece_parts()[split.owned], full.piece_parts()[at][split.owned])
    # the ghost-penalty pairs of the owned pieces are one rank's
    pairs = at[shared.ghost]
    mine = np.isin(shared.ghost[:, 0], split.owned)
    whole = {tuple(p) for p in full.ghost[np.isin(full.ghost[:, 0], at[split.owned])]}
    assert {tuple(p) for p in pairs[mine]} == whole
    # and the answer is the one-rank answer
    par = solve_static(problem, shared, world, gather_all=True)
    ser = solve_static(problem, full, PETSc.COMM_SELF, gather_all=True)
    scale = np.abs(ser.all_cover_u).max()
    assert scale > 0
    assert np.abs(par.all_cover_u - ser.all_cover_u).max() <= 1e-10 * scale
    assert np.abs(par.piece_u() - ser.piece_u()[at[split.owned]]).max() <= 1e-10 * scale


@two_ranks
def test_column_shared_geometry_equals_one_rank():
    _check(column(0.25))


@two_ranks
def test_slivers_across_the_ranks_equal_one_rank():
    problem = sliver_parallelogram()
    assert len(discretize(problem).ghost) > 0
    _check(problem)


@two_ranks
def test_two_bodies_and_a_hole_equal_one_rank():
    _check(two_bodies_with_hole())


SCENE = """
[scene]
name = "column"
plane = "strain"
gravity = 9.81
[mesh]
size = 0.25
[material]
young = 30e6
poisson = 0.3
unit_weight = 20e3
[domain]
boundary = [[0.013, 0.017], [3.013, 0.017], [3.013, 8.017], [0.013, 8.017]]
[[supports]]
side = "bottom"
fix = "xy"
[[supports]]
side = "left"
fix = "x"
[[probes]]
name = "mid"
point = [1.5, 4.0]
[[probes]]
name = "top"
point = [2.9, 8.0]
[analysis]
dynamic = "off"
"""


def test_a_run_without_cracks_shares_the_geometry_and_gives_one_rank_probes(monkeypatch):
    """The command line's path: the static stage takes the shared geometry, and the probes and
    counts in summary.json are the one-rank ones."""
    import json
    import shutil
    import tempfile
    from pathlib import Path

    import pmm.static_stage as stage_module
    from pmm import cli
    from pmm.problem import problem_from_scene
    from pmm.scene import load_scene
    from pmm.snapshot import probe_values

    comm = PETSc.COMM_WORLD.tompi4py()
    tmp = Path(comm.bcast(tempfile.mkdtemp(prefix="pmm-dgeom-") if comm.rank == 0 else None))
    seen = []
    real = stage_module.discretize
    monkeypatch.setattr(stage_module, "discretize",
                        lambda p, c=None, **kw: seen.append(real(p, c, **kw)) or seen[-1])
    try:
        if comm.rank == 0:
            (tmp / "column.toml").write_text(SCENE)
        comm.barrier()
        assert cli.main([str(tmp / "column.toml"), "--out", str(tmp / "out"), "--quiet"]) == 0
        summary = json.loads((tmp / "out" / "summary.json").read_text())
        scene = load_scene(tmp / "column.toml")
    finally:
        comm.barrier()
        if comm.rank == 0:
            shutil.rmtree(tmp, ignore_errors=True)
    assert (seen[0].split is not None) == (comm.size > 1)
    problem = problem_from_scene(scene)
    full = discretize(problem)
    ser = solve_static(problem, full, PETSc.COMM_SELF)
    expect = probe_values(problem, full, ser, [np.asarray(p.point, float) for p in scene.probes])
    assert summary["mesh"]["elements"] == len(full.pieces)
    assert summary["mesh"]["covers"] == full.covers.n
    for probe, e in zip(scene.probes, expect):
        got = summary["probes"][probe.name][0]
        scale = np.abs(e["displacement"]).max()
        assert np.abs(np.subtract(got["displacement"], e["displacement"])).max() <= 1e-9 * scale
        s = np.abs(e["stress"]).max()
        assert np.abs(np.subtract(got["stress"], e["stress"])).max() <= 1e-9 * s


NEEDLE = """
[scene]
name = "needle"
[mesh]
size = 0.5
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[domain]
boundary = [[0, 0], [10, 0], [10, 5], [5.000000001, 5], [5, 8], [4.999999999, 5], [0, 5]]
[[supports]]
side = "bottom"
"""


def test_fragments_are_refused_alike_on_every_rank(monkeypatch):
    """A needle the mesh cuts into fragments: the shared geometry finds the parts over the
    ranks and refuses the scene on every rank with the one-rank message."""
    import tomllib

    import pmm.scene
    from pmm.problem import problem_from_scene
    from pmm.refuse import refuse_unsound
    from pmm.scene import SceneError, parse_scene

    monkeypatch.setattr(pmm.scene, "MIN_FEATURE", 0.0)
    scene = parse_scene(tomllib.loads(NEEDLE), "needle.toml")
    problem = problem_from_scene(scene)
    messages = []
    for disc in (discretize(problem), discretize(problem, PETSc.COMM_WORLD.tompi4py())):
        with pytest.raises(SceneError) as err:
            refuse_unsound(scene, problem, disc)
        messages.append(str(err.value))
    assert "attached to nothing" in messages[0]
    assert messages[1] == messages[0]

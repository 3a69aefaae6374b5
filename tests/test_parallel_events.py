"""A growth event patches the distributed system (pmm.parallel.patch): the patched matrix,
right-hand side and solution equal a full rebuild's to round-off, with and without contact.
The same checks run on two ranks in tests/mpi/test_parallel_events_mpi.py."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.contact.iteration import contact_points, couplings, solve_with_contact  # noqa: E402
from pmm.contact.law import joint_law  # noqa: E402
from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.parallel.patch import owned_rows  # noqa: E402
from pmm.parallel.petsc import element_dofs  # noqa: E402
from pmm.problem import (CrackData, Dirichlet, MaterialData, Neumann, Problem,  # noqa: E402
                         body_polygon)
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402
from pmm.static_assembly import (assemble_static, owned_cover_xy,  # noqa: E402
                                 reassemble_static)


def _edge(x0, y0, x1, y1) -> np.ndarray:
    return np.array([[0, 0, x0, y0, x1, y1]], float)


def pulled_plate() -> Problem:
    """An 8 x 8 plate under gravity, fixed below and pulled on top, with a pressurized crack."""
    body = body_polygon([(-4, -4), (4, -4), (4, 4), (-4, 4)])
    return Problem(h=0.25, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3, 2e4)],
                   cracks=[CrackData(np.array([[-0.6, -0.1], [0.5, 0.05]]), pressure=1e4)],
                   dirichlet=[Dirichlet(_edge(-4, -4, 4, -4), "xy")],
                   neumann=[Neumann(_edge(-4, 4, 4, 4), traction=(0.0, 1e4))])


def pressed_block() -> Problem:
    """A block with an inclined closed crack under compression, on rollers (contact)."""
    body = body_polygon([(0.013, 0.017), (4.013, 0.017), (4.013, 4.017), (0.013, 4.017)])
    return Problem(h=0.2, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3)],
                   cracks=[CrackData(np.array([[1.2, 1.4], [2.6, 2.2]]))],
                   dirichlet=[Dirichlet(_edge(0.013, 0.017, 4.013, 0.017), "y"),
                              Dirichlet(_edge(0.013, 0.017, 0.013, 4.017), "x")],
                   neumann=[Neumann(_edge(0.013, 4.017, 4.013, 4.017), pressure=1e5),
                            Neumann(_edge(4.013, 0.017, 4.013, 4.017), pressure=4e4)])


PLATE_PATH = [(1.0, 0.3), (1.6, 0.2), (2.3, 0.45)]
BLOCK_PATH = [(2.95, 2.45), (3.3, 2.8)]


def on_ranks_boundary(problem: Problem, disc) -> tuple[Problem, list]:
    """The problem with its crack moved up or down onto the ranks' boundary of ``disc`` (0.4 h
    below the lowest node row of rank 1), and PLATE_PATH moved with it."""
    y = disc.grid.node_xy(disc.covers.node[disc.split.bounds[1]])[1] - 0.4 * problem.h
    dy = y - problem.cracks[0].points[:, 1].mean()
    crack = replace(problem.cracks[0], points=problem.cracks[0].points + [0.0, dy])
    return replace(problem, cracks=[crack]), [(x, yy + dy) for x, yy in PLATE_PATH]


def grown(problem: Problem, to) -> tuple[Problem, np.ndarray]:
    """The problem with its crack's last tip grown to ``to``, and the new segment."""
    pts = problem.cracks[0].points
    to = np.asarray(to, float)
    crack = replace(problem.cracks[0], points=np.vstack([pts, to]))
    return replace(problem, cracks=[crack]), np.stack([pts[-1], to])


def differences(a, b, n_covers: int) -> tuple[float, float]:
    """The largest differences of two systems' matrices and right-hand sides, relative to
    their largest entries (over the ranks)."""
    ra, rb = owned_rows(a.A, a.b, 0), owned_rows(b.A, b.b, 0)
    d = ra.csr(n_covers) - rb.csr(n_covers)
    mpi = PETSc.COMM_WORLD.tompi4py()
    big = lambda x: mpi.allreduce(float(np.abs(x).max(initial=0.0)), op=max)  # noqa: E731
    return (big(d.data) / big(np.concatenate([rb.d_val, rb.o_val])),
            big(ra.rhs - rb.rhs) / big(rb.rhs))


def grow_and_compare(problem: Problem, path, comm, law=None) -> list[dict]:
    """Grow along ``path`` one event at a time; after each, compare the patched system on
    ``comm`` with a full rebuild on ``comm`` and the solutions with a rebuild's on one rank."""
    apply_solver_options({})
    disc = discretize(problem)
    pairs = couplings(contact_points(problem, disc), disc) if law is not None else None
    bulk = assemble_static(problem, disc, comm, law is None, pairs)
    out = []
    try:
        for to in path:
            problem, seg = grown(problem, to)
            disc, _ = rediscretize(problem, disc, [seg])
            points = contact_points(problem, disc) if law is not None else None
            pairs = couplings(points, disc) if law is not None else None
            before = getattr(bulk.dist, "rows", None)   # a patched system's rows
            patched = reassemble_static(problem, disc, bulk, comm, pairs, in_place=True)
            in_place = before is not None and patched.dist.rows.buffers()[0] is before.buffers()[0]
            bulk.destroy()
            bulk = patched
            fresh_disc = discretize(problem)
            fresh = assemble_static(problem, fresh_disc, comm, law is None, pairs)
            dm, df = differences(patched, fresh, disc.covers.n)
            fresh.destroy()
            if law is None:
                u = solve_static(problem, disc, comm, gather_all=True, assembly=patched)
                ref = solve_static(problem, fresh_disc, PETSc.COMM_SELF, gather_all=True)
                state = ref_state = None
            else:
                res = solve_with_contact(problem, disc, comm, law, 30, assembly=patched,
                                         points=points)
                rres = solve_with_contact(problem, fresh_disc, PETSc.COMM_SELF, law, 30)
                u, ref, state, ref_state = res.solution, rres.solution, res.state, rres.state
            du = (np.abs(u.all_cover_u - ref.all_cover_u).max()
                  / np.abs(ref.all_cover_u).max())
            same_xy = np.array_equal(patched.dist.owned_xy, owned_cover_xy(disc, patched.layout))
            out.append({"patched": patched.timings["reused"], "in_place": in_place,
                        "xy": bool(comm.tompi4py().allreduce(int(same_xy), op=min)),
                        "matrix": dm, "rhs": df,
                        "u": du, "same_states": state is None or np.array_equal(state, ref_state),
                        "room": _has_room(patched, pairs) if pairs is not None else True,
                        "lo": patched.layout.lo})
    finally:
        bulk.destroy()
    return out


def _has_room(assembly, pairs) -> bool:
    """Whether the contact pairs' blocks are all in the matrix's pattern (no new nonzero)."""
    A = assembly.A.duplicate(copy=True)
    A.setOption(PETSc.Mat.Option.NEW_NONZERO_ALLOCATION_ERR, True)
    lay = assembly.layout
    mine = lay.couplings >= assembly.n_ghost
    dofs = element_dofs(lay.coupling_covers[mine]).astype(PETSc.IntType)
    ok = 1
    try:
        if len(dofs):
            A.setValuesLocalRCV(dofs, dofs, np.ones((len(dofs), 12, 12)),
                                addv=PETSc.InsertMode.ADD_VALUES)
        A.assemble()
    except PETSc.Error:
        ok = 0
    finally:
        A.destroy()
    return bool(PETSc.COMM_WORLD.tompi4py().allreduce(ok, op=min)) and len(pairs[0]) > 0


def check(results: list[dict]) -> None:
    assert all(r["patched"] for r in results)       # patched, not rebuilt
    assert all(r["in_place"] for r in results[1:])  # in the previous patched system's arrays
    assert all(r["xy"] for r in results)            # the covers' positions carried over
    for r in results:
        assert r["matrix"] <= 1e-13 and r["rhs"] <= 1e-13, r
        assert r["u"] <= 1e-10, r
        assert r["same_states"] and r["room"], r


def test_patched_growth_equals_a_rebuild():
    check(grow_and_compare(pulled_plate(), PLATE_PATH, PETSc.COMM_WORLD))


def test_patched_growth_with_contact_equals_a_rebuild():
    law = joint_law(1e7, 0.2, 0.0, 40.0, 0.0, 0.0)
    check(grow_and_compare(pressed_block(), BLOCK_PATH, PETSc.COMM_WORLD, law))


@pytest.mark.parametrize("step", ["_departures", "_patched"])
def test_a_patch_failing_on_one_rank_fails_on_every_rank(monkeypatch, step):
    """A check that fails on the last rank only, before or after the rows that change rank
    are exchanged, raises the same PatchError on every rank (no rank is left waiting in the
    exchange or in the matrix's creation)."""
    import pmm.parallel.patch as patch

    comm = PETSc.COMM_WORLD
    real = getattr(patch, step)

    def failing(*args, **kwargs):
        if comm.rank == comm.size - 1:
            raise patch.PatchError("a row is neither moved nor built again")
        return real(*args, **kwargs)

    monkeypatch.setattr(patch, step, failing)
    problem = pulled_plate()
    disc = discretize(problem)
    bulk = assemble_static(problem, disc, comm)
    problem, seg = grown(problem, PLATE_PATH[0])
    disc, _ = rediscretize(problem, disc, [seg])
    try:
        with pytest.raises(patch.PatchError) as err:
            reassemble_static(problem, disc, bulk, comm)
    finally:
        bulk.destroy()
    assert "a row is neither moved nor built again" in str(err.value)
    if comm.size > 1:
        assert f"(rank {comm.size - 1} of {comm.size})" in str(err.value)

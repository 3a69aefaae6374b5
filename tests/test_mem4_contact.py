"""The open-close iteration's solves add the contact terms into the bulk system itself (the
room its pattern holds for them) and set the touched entries back after each solve: no copy of
the bulk matrix is alive beside the solver's set-up, the bulk system is bit for bit what it
was, and the answer is the one the copy gave. The two-rank side is in
tests/mpi/test_mem4_contact_mpi.py."""

from __future__ import annotations

import numpy as np
import pytest
from petsc4py import PETSc

import pmm.solvers.static as static
from pmm.contact.iteration import contact_points, couplings, solve_with_contact
from pmm.contact.law import joint_law
from pmm.discretize import discretize
from pmm.problem import CrackData, Dirichlet, MaterialData, Neumann, Problem, body_polygon
from pmm.solvers.options import apply_solver_options
from pmm.static_assembly import assemble_static


def compressed_block(h: float = 0.25) -> Problem:
    """A block with an inclined closed crack, compressed on top and on one side."""
    body = body_polygon([(0.013, 0.017), (4.013, 0.017), (4.013, 4.017), (0.013, 4.017)])
    s = lambda x0, y0, x1, y1: np.array([[0, 0, x0, y0, x1, y1]], float)  # noqa: E731
    crack = np.array([[1.2, 1.4], [2.9, 2.4]])
    return Problem(h=h, bodies=[body], body_material=np.array([0]),
                   materials=[MaterialData(1e7, 0.3)], cracks=[CrackData(crack)],
                   dirichlet=[Dirichlet(s(0.013, 0.017, 4.013, 0.017), "y"),
                              Dirichlet(s(0.013, 0.017, 0.013, 4.017), "x")],
                   neumann=[Neumann(s(0.013, 4.017, 4.013, 4.017), pressure=1e5),
                            Neumann(s(4.013, 0.017, 4.013, 4.017), pressure=4e4)])


def system_values(A: PETSc.Mat, b: PETSc.Vec) -> tuple:
    ptr, idx, val = A.getValuesCSR()
    return ptr.copy(), idx.copy(), val.copy(), b.getArray(readonly=True).copy()


def contact_run(comm, friction: float, monkeypatch, in_place: bool = True):
    """The open-close iteration on a kept bulk system; returns the result, the bulk system's
    values before and after, and the matrices the contact terms went into."""
    apply_solver_options({})
    problem = compressed_block()
    disc = discretize(problem)
    law = joint_law(1e7, problem.h, 0.0, friction, 0.0, 0.0)
    points = contact_points(problem, disc)
    bulk = assemble_static(problem, disc, comm, face_loads=False,
                           couplings=couplings(points, disc))
    seen = []
    add = static._add_extra

    def spy(A, b, extra, assembly):
        seen.append(A.handle)
        return add(A, b, extra, assembly)

    with monkeypatch.context() as m:
        m.setattr(static, "_add_extra", spy)
        if not in_place:
            m.setattr(static, "extra_in_pattern", lambda extra, assembly: False)
        try:
            before = system_values(bulk.A, bulk.b)
            result = solve_with_contact(problem, disc, comm, law, 30, assembly=bulk,
                                        points=points)
            after = system_values(bulk.A, bulk.b)
            handle = bulk.A.handle
        finally:
            bulk.destroy()
    return result, before, after, seen, handle


@pytest.mark.parametrize("friction", [40.0, 5.0], ids=["stick", "slip"])
def test_contact_terms_go_into_the_bulk_matrix_and_come_out_exactly(friction, monkeypatch):
    r, before, after, seen, handle = contact_run(PETSc.COMM_SELF, friction, monkeypatch)
    assert seen and all(h == handle for h in seen)      # every solve: the bulk matrix itself
    for a, b in zip(before, after):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    if friction < 10:
        assert r.iterations > 1 and np.any(r.state == 2)    # several solves, some slipping
    else:
        assert np.all(r.state == 1)
    copy, _, _, seen_copy, h2 = contact_run(PETSc.COMM_SELF, friction, monkeypatch, False)
    assert seen_copy and all(h != h2 for h in seen_copy)   # the old path: a copy each solve
    assert np.array_equal(copy.state, r.state) and copy.iterations == r.iterations
    u, v = r.solution.all_cover_u, copy.solution.all_cover_u
    assert np.abs(u - v).max() <= 1e-12 * np.abs(v).max()


def test_saved_entries_are_few_and_int32(monkeypatch):
    """What is saved is the touched rows' entries only, in PETSc's index type."""
    problem = compressed_block()
    disc = discretize(problem)
    points = contact_points(problem, disc)
    _, covers = couplings(points, disc)
    bulk = assemble_static(problem, disc, PETSc.COMM_SELF, face_loads=False,
                           couplings=(points.piece_a, covers))
    try:
        saved = static.save_entries(bulk.A, bulk.b, covers)
        nnz = bulk.A.getInfo()["nz_used"]
        touched = np.unique(static.element_dofs(covers))
        assert np.array_equal(saved.b_rows, touched)
        assert 0 < len(saved.vals) < 0.5 * nnz
        assert saved.rows.dtype == saved.cols.dtype == PETSc.IntType
        # every entry of every element's block is among the saved ones
        d = static.element_dofs(covers)
        want = np.unique(np.stack([np.repeat(d, d.shape[1], axis=1).ravel(),
                                   np.tile(d, (1, d.shape[1])).ravel()]), axis=1)
        got = set(zip(saved.rows.tolist(), saved.cols.tolist()))
        assert all((int(i), int(j)) in got for i, j in want.T)
    finally:
        bulk.destroy()

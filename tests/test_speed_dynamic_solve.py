"""The dynamic stage's solve with contact springs that differ from the factored ones: GCR with
its directions kept (pmm.solvers.recycled) gives the solution of the current operator, and a
second solve with the same springs and another right-hand side needs no new back-substitution;
the cached spring matrix is the pairs' blocks."""

from __future__ import annotations

import numpy as np
from petsc4py import PETSc

from pmm.solvers.recycled import RecycledGCR


def _system(n=80, rank=3, seed=0):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    B = A @ A.T + n * np.eye(n)
    V = rng.standard_normal((n, rank))
    C = V @ np.diag([1e4, 3e3, 1e3][:rank]) @ V.T      # stiff springs: a low-rank change
    return B, C, rng


def test_recycled_gcr_solves_and_reuses_its_directions():
    B, C, rng = _system()
    Binv = np.linalg.inv(B)
    gcr = RecycledGCR(len(B), 40)
    springs = lambda x: x @ C.T if x.ndim == 2 else C @ x      # noqa: E731
    base = lambda x: B @ x                                      # noqa: E731
    prec = lambda r: Binv @ r                                   # noqa: E731
    key = object()
    b1, b2 = rng.standard_normal(len(B)), rng.standard_normal(len(B))
    x1, added1 = gcr.solve(base, springs, key, prec, b1, prec(b1), 1e-12, 20)
    assert np.allclose(x1, np.linalg.solve(B + C, b1), rtol=1e-9, atol=0)
    assert 1 <= added1 <= 4                       # rank 3: at most 4 in exact arithmetic
    x2, added2 = gcr.solve(base, springs, key, prec, b2, prec(b2), 1e-12, 20)
    assert np.allclose(x2, np.linalg.solve(B + C, b2), rtol=1e-9, atol=0)
    assert added2 == 0                            # the kept directions span the change
    # other springs (a new search): the kept directions' products are made anew
    C2 = 1.1 * C
    x3, added3 = gcr.solve(base, lambda x: x @ C2.T if x.ndim == 2 else C2 @ x, object(),
                           prec, b1, prec(b1), 1e-12, 20)
    assert np.allclose(x3, np.linalg.solve(B + C2, b1), rtol=1e-9, atol=0)
    assert added3 == 0


def test_recycled_gcr_reports_no_convergence():
    B, C, rng = _system(rank=3)
    gcr = RecycledGCR(len(B), 40)
    b = rng.standard_normal(len(B))
    x, added = gcr.solve(lambda x: B @ x, lambda x: x @ C.T if x.ndim == 2 else C @ x,
                         object(), lambda r: r / np.trace(B) * len(B), b, np.zeros_like(b),
                         1e-14, 2)
    assert added is None and not x.any()


def test_dynamic_solver_with_changed_springs_equals_a_fresh_factorization(tmp_path):
    from test_contact_cycle import slab_scene

    from pmm.contact.motion import MovingContact
    from pmm.discretize import discretize
    from pmm.dynamic_stage import densities
    from pmm.problem import problem_from_scene
    from pmm.scene import load_scene
    from pmm.solvers.dynamic import DynamicSolver, _spring_matrix
    from pmm.parallel.petsc import element_dofs

    path = tmp_path / "slab.toml"
    path.write_text(slab_scene(25.0, "on"))
    scene = load_scene(path)
    problem = problem_from_scene(scene)
    disc = discretize(problem)
    opts = PETSc.Options()
    given = {"dyn_ksp_type": "preonly", "dyn_pc_type": "lu"}
    for k, v in given.items():
        opts.setValue(k, v)
    try:
        solver = DynamicSolver(problem, disc, PETSc.COMM_WORLD, densities(scene))
        fresh = DynamicSolver(problem, disc, PETSc.COMM_WORLD, densities(scene))
        contact = MovingContact(scene, problem, disc)
        u = np.zeros(disc.n_dofs)
        contact.search(u, u)
        extra = contact.terms()
        assert len(extra.covers) > 0
        n = disc.n_dofs
        x = np.random.default_rng(1).standard_normal(n)
        dofs = element_dofs(extra.covers)
        pairs = np.bincount(dofs.ravel(), np.einsum("mij,mj->mi", extra.K, x[dofs]).ravel(), n)
        assert np.allclose(_spring_matrix(extra, n) @ x, pairs, rtol=1e-13,
                           atol=1e-13 * np.abs(pairs).max())
        c0 = 1.0 / (0.25 * scene.dynamic.time_step ** 2)
        b = solver.external() + 1e3 * x
        solver.set_step(c0, None)           # factored without the springs
        y1 = solver.solve(b, extra)
        y2 = solver.solve(2.0 * b, extra)   # the same springs: the kept directions
        fresh.refactor(c0, extra)
        ref = fresh.solve(b, extra)         # factored with them: a back-substitution
        assert fresh.factorizations == 1 and fresh.back_substitutions == 1
        assert np.linalg.norm(y1 - ref) <= 1e-8 * np.linalg.norm(ref)
        assert np.linalg.norm(y2 - 2.0 * ref) <= 1e-8 * np.linalg.norm(ref)
        solver.destroy()
        fresh.destroy()
    finally:
        for k in given:
            opts.delValue(k)

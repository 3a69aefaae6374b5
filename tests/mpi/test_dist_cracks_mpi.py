"""Run with mpirun -n 2: geometry over the ranks with cracks, growth and contact. Each rank cuts
its window of the grid with the cracks; after an event it re-cuts only its window's triangles
near the new segment, and the event says what changed in the global numbering, so the
distributed system is patched. The windows' pieces, covers, crack faces and contact points are
one rank's (the pieces bit for bit, the covers numbered alike, the contact points in one rank's
order), the tips judged on their gathered surroundings are one rank's bit for bit on the same
cover values, and the solutions equal one rank's to round-off."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_parallel_events as tpe  # noqa: E402
from test_contact import patch_problem  # noqa: E402

from pmm.contact.iteration import contact_points, solve_with_contact  # noqa: E402
from pmm.contact.law import joint_law  # noqa: E402
from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.fracture.tips import evaluate_tips  # noqa: E402
from pmm.geometry.pieces import strip_of  # noqa: E402
from pmm.solvers.options import apply_solver_options  # noqa: E402
from pmm.solvers.static import solve_static  # noqa: E402

two_ranks = pytest.mark.skipif(PETSc.COMM_WORLD.getSize() < 2, reason="needs 2 MPI ranks")
MPI = PETSc.COMM_WORLD.tompi4py()


def place(full, shared) -> np.ndarray:
    """Index in the whole build of each piece of the rank's table (same triangle, same place
    within it)."""
    tri = shared.pieces.tri
    return np.searchsorted(full.pieces.tri, tri) + np.arange(len(tri)) - np.searchsorted(tri, tri)


def check_geometry(full, shared) -> np.ndarray:
    """The rank's table is one rank's pieces, covers, faces; returns their places."""
    split = shared.split
    assert split is not None and split.n_pieces == len(full.pieces)
    assert MPI.allreduce(len(split.owned)) == len(full.pieces)
    assert MPI.allreduce(int(len(shared.pieces) < len(full.pieces)), op=max) == 1
    at = place(full, shared)
    for key in ("tri", "area", "centroid", "cut", "body"):
        assert np.array_equal(getattr(full.pieces, key)[at], getattr(shared.pieces, key)), key
    pc = shared.covers.piece_covers
    known = pc >= 0
    assert known.all()
    assert np.array_equal(pc, full.covers.piece_covers[at])
    assert np.array_equal(shared.covers.node, full.covers.node)
    assert np.array_equal(shared.weak_cover, full.weak_cover)
    assert shared.n_parts() == full.n_parts()
    assert np.array_equal(shared.piece_parts(), full.piece_parts()[at])
    # the crack faces of the owned pieces are one rank's, in its order
    own = split.owned
    mine = np.isin(shared.faces.piece, own)
    whole = np.isin(full.faces.piece, at[own])
    assert np.array_equal(at[shared.faces.piece[mine]], full.faces.piece[whole])
    assert np.array_equal(shared.faces.xy[mine], full.faces.xy[whole])
    assert np.array_equal(shared.face_crack[mine], full.face_crack[whole])
    return at


def check_contact_points(problem, full, shared, at) -> None:
    """Every rank finds one rank's contact points, in its order, on its own table."""
    a, b = contact_points(problem, full), contact_points(problem, shared)
    assert len(a) > 0 and len(a) == len(b)
    assert np.array_equal(a.xy, b.xy)
    assert np.array_equal(a.piece_a, at[b.piece_a]) and np.array_equal(a.piece_b, at[b.piece_b])
    for key in ("phi_a", "phi_b", "normal", "weight", "crack"):
        assert np.array_equal(getattr(a, key), getattr(b, key)), key


def check_tips(problem, full, shared, at, cover_u) -> None:
    """On the same cover values the tips judged on the gathered surroundings are one rank's
    to the last bit, with both criteria."""
    for method, r0 in (("interaction_integral", None), ("sampled_stress", 0.3)):
        ser = evaluate_tips(problem, full, cover_u[full.covers.piece_covers].reshape(-1, 6),
                            method, r0, [1.0] * len(problem.cracks), None, 0.5)
        par = evaluate_tips(problem, shared,
                            cover_u[shared.covers.piece_covers].reshape(-1, 6), method, r0,
                            [1.0] * len(problem.cracks), None, 0.5)
        assert len(ser) == len(par) > 0
        for s, p in zip(ser, par):
            assert (s.K_I, s.K_II, s.T, s.sigma_theta_max, s.kink, s.grows) == \
                   (p.K_I, p.K_II, p.T, p.sigma_theta_max, p.kink, p.grows)
    assert ser[0].K_I != 0.0


def close(a: np.ndarray, b: np.ndarray, tol: float = 1e-10) -> None:
    scale = np.abs(b).max()
    assert scale > 0 and np.abs(a - b).max() <= tol * scale


@two_ranks
def test_open_crack_growth_windows_equal_one_rank():
    """A pressurized crack in a pulled plate grown by three events: after each, the windows
    re-cut only near the new segment and stay one rank's geometry; the tips and the solution
    are one rank's."""
    apply_solver_options({})
    problem = tpe.pulled_plate()
    full, shared = discretize(problem), discretize(problem, MPI)
    for k, to in enumerate([None] + tpe.PLATE_PATH):
        if to is not None:
            problem, seg = tpe.grown(problem, to)
            full, s_stats = rediscretize(problem, full, [seg])
            shared, p_stats = rediscretize(problem, shared, [seg])
            assert p_stats == s_stats
        at = check_geometry(full, shared)
        if to is not None:      # the event in the global numbering is one rank's
            ev, fev = shared.event.covers, full.event.covers
            assert shared.event.edges_kept and full.event.edges_kept
            assert np.array_equal(ev.old_to_new, fev.old_to_new)
            assert np.array_equal(ev.refound, fev.refound)
            # the star's pieces the rank holds whole (all three covers known) are one rank's
            assert set(at[ev.star]) <= set(fev.star)
            assert set(fev.star) & set(at[shared.split.owned]) <= set(at[ev.star])
        ser = solve_static(problem, full, PETSc.COMM_SELF, gather_all=True)
        par = solve_static(problem, shared, PETSc.COMM_WORLD, gather_all=True)
        close(par.all_cover_u, ser.all_cover_u)
        check_tips(problem, full, shared, at, ser.all_cover_u)
    # a fresh window build of the grown problem numbers the covers as the re-cut one (its
    # pieces differ in round-off: the gap strip of the longer crack, as on one rank)
    fresh = discretize(problem, MPI)
    assert np.array_equal(fresh.covers.piece_covers, shared.covers.piece_covers)
    assert np.allclose(fresh.pieces.area, shared.pieces.area, rtol=1e-12, atol=0)


@two_ranks
def test_contact_on_a_closed_crack_and_its_growth_equal_one_rank():
    """A closed crack under compression (open-close iteration with friction), grown by two
    events: every rank holds the face pieces, finds one rank's contact points and the
    iteration settles as on one rank."""
    apply_solver_options({})
    law = joint_law(1e7, 0.2, 0.0, 40.0, 0.0, 0.0)
    problem = tpe.pressed_block()
    full, shared = discretize(problem), discretize(problem, MPI, contact=True)
    for to in [None] + tpe.BLOCK_PATH:
        if to is not None:
            problem, seg = tpe.grown(problem, to)
            full, _ = rediscretize(problem, full, [seg])
            shared, _ = rediscretize(problem, shared, [seg])
        at = check_geometry(full, shared)
        check_contact_points(problem, full, shared, at)
        held = held_from_afar(shared)
        ser = solve_with_contact(problem, full, PETSc.COMM_SELF, law, 30)
        par = solve_with_contact(problem, shared, PETSc.COMM_WORLD, law, 30)
        assert np.array_equal(ser.state, par.state) and ser.iterations == par.iterations
        close(par.solution.all_cover_u, ser.solution.all_cover_u)
    assert MPI.allreduce(held) > 0          # the grown crack reaches beyond a window


def held_from_afar(disc) -> int:
    """Pieces of the rank's table outside its window (gathered for contact), which it does
    not assemble."""
    win = disc.split.win
    strip = strip_of(disc.grid, disc.pieces.tri)
    far = (strip < win.c0) | (strip >= win.c1 - 1)
    assert not np.isin(np.flatnonzero(far), disc.split.owned).any()
    return int(far.sum())


@two_ranks
def test_two_bodies_in_contact_equal_one_rank():
    """Two stacked bodies pressed together (the penalty patch): the interface's pieces are
    gathered, the contact points and the answer are one rank's."""
    apply_solver_options({})
    law = joint_law(1e7, 0.2, 0.0, 30.0, 0.0, 0.0)
    problem = patch_problem(True)
    full, shared = discretize(problem), discretize(problem, MPI, contact=True)
    at = check_geometry(full, shared)
    check_contact_points(problem, full, shared, at)
    ser = solve_with_contact(problem, full, PETSc.COMM_SELF, law, 30)
    par = solve_with_contact(problem, shared, PETSc.COMM_WORLD, law, 30)
    assert MPI.allreduce(held_from_afar(shared)) > 0 and np.array_equal(ser.state, par.state)
    close(par.solution.all_cover_u, ser.solution.all_cover_u)


@two_ranks
@pytest.mark.parametrize("case", ["open", "contact"])
def test_an_event_patches_the_system_on_shared_geometry(case):
    """After an event on the shared geometry the distributed system is patched (the event
    says what changed in the global numbering), and equals a full assembly's; the solution
    equals one rank's."""
    from pmm.contact.iteration import couplings
    from pmm.static_assembly import assemble_static, reassemble_static
    apply_solver_options({})
    contact = case == "contact"
    problem, path = ((tpe.pressed_block(), tpe.BLOCK_PATH) if contact else
                     (tpe.pulled_plate(), tpe.PLATE_PATH))
    law = joint_law(1e7, 0.2, 0.0, 40.0, 0.0, 0.0)
    world = PETSc.COMM_WORLD
    shared = discretize(problem, MPI, contact=contact)
    pairs = couplings(contact_points(problem, shared), shared) if contact else None
    bulk = assemble_static(problem, shared, world, not contact, pairs)
    for to in path:
        problem, seg = tpe.grown(problem, to)
        shared, _ = rediscretize(problem, shared, [seg])
        assert shared.event is not None and shared.event.edges_kept
        pairs = couplings(contact_points(problem, shared), shared) if contact else None
        patched = reassemble_static(problem, shared, bulk, world, pairs)
        full = assemble_static(problem, shared, world, not contact, pairs)
        assert patched.timings["reused"]
        dA, db = tpe.differences(patched, full, shared.covers.n)
        assert dA <= 1e-12 and db <= 1e-12
        bulk.destroy()
        full.destroy()
        bulk = patched
        whole = discretize(problem)
        if contact:
            par = solve_with_contact(problem, shared, world, law, 30, assembly=bulk).solution
            ser = solve_with_contact(problem, whole, PETSc.COMM_SELF, law, 30).solution
        else:
            par = solve_static(problem, shared, world, gather_all=True, assembly=bulk)
            ser = solve_static(problem, whole, PETSc.COMM_SELF, gather_all=True)
        close(par.all_cover_u, ser.all_cover_u, 1e-9)
    bulk.destroy()

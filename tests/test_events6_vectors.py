"""The vectors of a patched system are made with one collective (pmm.parallel.petsc
.vectors_like_rows: one MatCreateVecs, duplicates of it; the right-hand side a duplicate of the
near-null space's vector): they are laid out like the matrix's rows, start at zero, share no
memory, and hold what they held before (the rigid-body modes equal PETSc's, the right-hand side
the patched rows' own, as a copy). Also run on two ranks by
tests/mpi/test_events6_vectors_mpi.py."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import test_parallel_events as tpe  # noqa: E402

from pmm.discretize import discretize, rediscretize  # noqa: E402
from pmm.parallel.patch import matrix_of_rows, vector_of_rows  # noqa: E402
from pmm.parallel.petsc import rigid_modes, vectors_like_rows  # noqa: E402
from pmm.static_assembly import assemble_static, owned_cover_xy, reassemble_static  # noqa: E402


def petsc_rigid_modes_of(A: PETSc.Mat, xy: np.ndarray) -> np.ndarray:
    """PETSc's rigid-body modes (this rank's rows, (2 n, 3)) at the owned positions xy of A's
    rows (MatNullSpaceCreateRigidBody on A's layout)."""
    coords = A.createVecLeft()
    coords.setBlockSize(2)
    coords.getArray()[:] = xy.ravel()
    space = PETSc.NullSpace().createRigidBody(coords)
    out = np.stack([v.getArray().copy() for v in space.getVecs()], axis=1)
    space.destroy()
    coords.destroy()
    return out


def near_null_modes(A: PETSc.Mat) -> np.ndarray:
    vecs = A.getNearNullSpace().getVecs()
    for v in vecs:
        assert v.getOwnershipRange() == A.getOwnershipRange()
    return np.stack([v.getArray().copy() for v in vecs], axis=1)


def check_event_vectors(comm: PETSc.Comm, mpi) -> int:
    """Grow the pulled plate along its path with in-place events; at each, the patched
    system's vectors against PETSc's and the full assembly's. Returns the events checked."""
    problem = tpe.pulled_plate()
    disc = discretize(problem, mpi if comm.size > 1 else None)
    system = assemble_static(problem, disc, comm)
    n = 0
    try:
        for to in tpe.PLATE_PATH:
            problem, seg = tpe.grown(problem, to)
            disc, _ = rediscretize(problem, disc, [seg], in_place=True)
            patched = reassemble_static(problem, disc, system, comm, in_place=True)
            system.destroy()
            system = patched
            assert system.timings["reused"]
            A, b = system.A, system.b
            assert b.getOwnershipRange() == A.getOwnershipRange()
            assert b.getSize() == A.getSize()[0] == 2 * disc.covers.n
            # the right-hand side is a copy of the rows' own (a solver may change b)
            rhs = system.dist.rows.rhs
            assert np.array_equal(b.getArray(readonly=True), rhs)
            assert not np.shares_memory(b.getArray(readonly=True), rhs)
            # the rigid-body modes: PETSc's at the owned covers' positions, orthonormal
            xy = owned_cover_xy(disc, system.layout)
            ours = near_null_modes(A)
            assert np.abs(ours - petsc_rigid_modes_of(A, xy)).max(initial=0) < 1e-12
            gram = mpi.allreduce(ours.T @ ours) if comm.size > 1 else ours.T @ ours
            assert np.abs(gram - np.eye(3)).max() < 1e-12
            # and the full assembly's right-hand side
            full = assemble_static(problem, disc, comm)
            _, df = tpe.differences(system, full, disc.covers.n)
            full.destroy()
            assert df < 1e-13
            n += 1
    finally:
        system.destroy()
    return n


def test_vectors_like_rows_are_zero_apart_and_laid_out_like_the_rows():
    A = PETSc.Mat().createAIJ(((6, None), (6, None)), nnz=(1, 0), bsize=2, comm=PETSc.COMM_SELF)
    A.setUp()
    A.assemble()
    vecs = vectors_like_rows(A, 3)
    try:
        assert len(vecs) == 3
        for v in vecs:
            assert v.getSizes() == A.getSizes()[0]
            assert not v.getArray(readonly=True).any()
        vecs[1].getArray()[:] = 7.0
        assert not vecs[0].getArray(readonly=True).any()
        assert not vecs[2].getArray(readonly=True).any()
    finally:
        for v in vecs:
            v.destroy()
        A.destroy()


def test_a_matrix_without_near_null_space_still_gets_its_right_hand_side():
    problem = tpe.pulled_plate()
    disc = discretize(problem)
    system = assemble_static(problem, disc, PETSc.COMM_SELF)
    try:
        problem, seg = tpe.grown(problem, tpe.PLATE_PATH[0])
        disc, _ = rediscretize(problem, disc, [seg])
        patched = reassemble_static(problem, disc, system, PETSc.COMM_SELF)
        rows = patched.dist.rows
        bare = matrix_of_rows(rows, disc.covers.n, patched.dist.lgmap, PETSc.COMM_SELF)
        b = vector_of_rows(bare, rows, patched.dist.lgmap)
        assert b.getSizes() == bare.getSizes()[0]
        assert np.array_equal(b.getArray(readonly=True), rows.rhs)
        for obj in (b, bare):
            obj.destroy()
        patched.destroy()
    finally:
        system.destroy()


def test_patched_systems_vectors_on_one_rank():
    assert check_event_vectors(PETSc.COMM_SELF, None) == len(tpe.PLATE_PATH)


def test_the_rigid_modes_are_those_of_the_whole_positions():
    xy = np.random.default_rng(6).random((200, 2)) * 12.0 - 40.0
    A = PETSc.Mat().createAIJ((400, 400), nnz=1, comm=PETSc.COMM_SELF)
    A.setUp()
    A.assemble()
    try:
        assert np.abs(rigid_modes(xy) - petsc_rigid_modes_of(A, xy)).max() < 1e-12
    finally:
        A.destroy()

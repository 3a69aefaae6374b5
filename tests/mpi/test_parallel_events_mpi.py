"""Run with mpirun -n 2: a growth event patches the distributed system (rows move between the
ranks as the ranges follow the new cover count), and the patched system and its solution equal
a full rebuild's and the one-rank solution to round-off, with and without contact."""

from __future__ import annotations

import sys
from pathlib import Path

import petsc4py
import pytest

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import test_parallel_events as tpe  # noqa: E402

from pmm.contact.law import joint_law  # noqa: E402


def _moved(results: list[dict]) -> bool:
    """Whether a range end moved with an event (rows changed rank) on some rank."""
    los = [r["lo"] for r in results]
    return bool(PETSc.COMM_WORLD.tompi4py().allreduce(int(len(set(los)) > 1), op=max))


def test_patched_growth_on_two_ranks_equals_one_rank():
    results = tpe.grow_and_compare(tpe.pulled_plate(), tpe.PLATE_PATH, PETSc.COMM_WORLD)
    tpe.check(results)
    if PETSc.COMM_WORLD.size > 1:
        assert _moved(results)


def test_patched_growth_with_contact_on_two_ranks_equals_one_rank():
    law = joint_law(1e7, 0.2, 0.0, 40.0, 0.0, 0.0)
    results = tpe.grow_and_compare(tpe.pressed_block(), tpe.BLOCK_PATH, PETSc.COMM_WORLD, law)
    tpe.check(results)
    if PETSc.COMM_WORLD.size > 1:
        assert _moved(results)


@pytest.mark.parametrize("step", ["_departures", "_patched"])
def test_a_patch_failing_on_one_rank_fails_on_both(monkeypatch, step):
    tpe.test_a_patch_failing_on_one_rank_fails_on_every_rank(monkeypatch, step)

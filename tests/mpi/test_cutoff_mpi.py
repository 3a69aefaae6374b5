"""Run with mpirun -n 2: with analysis.dynamic = "off" the static solve of a cut geometry
(tests/test_cutoff.py) gives the one-rank answer on two ranks, on the geometry shared over
them: the held mass completes with the same solved state, the sliding one fails on every rank
with exit 1 and the same error.

The held slope's path differed between one and two ranks from its 4th event on by up to
2e-7 m, its factor of safety by 6e-6 (12.048622 and 12.048544) and the mass probe by 2.5e-7
relatively: the interaction integral's quadrature triangulated a co-circular part (an
isosceles trapezoid) by Delaunay, whose diagonal the paths' 3e-13 m round-off chose
(tests/test_polish_quadrature). Its parts are snapped to a grid of 1e-9 h first: the factor
agrees to 7e-12 (12.048350249477 and 12.048350249558), the probe to 1e-12. The sliding
slope's is the same to round-off (factor 1.6e-14 apart).
"""

from __future__ import annotations

import json
import shutil
import sys
import tempfile
from pathlib import Path

import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from test_cutoff import (HELD, HELD_FACTOR, HELD_MASS, SLIDES, SLIDES_FACTOR,  # noqa: E402
                         STORED_REL, steps_written)

pytestmark = pytest.mark.skipif(MPI.COMM_WORLD.size < 2, reason="needs at least 2 MPI ranks")


def run_on_all_ranks(text: str, name: str):
    """(every rank's exit status, the summary, the series' step files) of the command line run
    over the world's ranks."""
    from pmm import cli

    comm = MPI.COMM_WORLD
    tmp = Path(comm.bcast(tempfile.mkdtemp(prefix="pmm-cutoff-") if comm.rank == 0 else None))
    try:
        if comm.rank == 0:
            (tmp / f"{name}.toml").write_text(text)
        comm.barrier()
        status = cli.main([str(tmp / f"{name}.toml"), "--out", str(tmp / name), "--quiet"])
        statuses = comm.allgather(status)
        comm.barrier()
        summary = json.loads((tmp / name / "summary.json").read_text())
        steps = steps_written(tmp, name)
    finally:
        comm.barrier()
        if comm.rank == 0:
            shutil.rmtree(tmp, ignore_errors=True)
    return statuses, summary, steps


def test_the_held_mass_completes_as_on_one_rank():
    statuses, s, steps = run_on_all_ranks(HELD, "cut")
    st = s["static"]
    assert statuses == [0] * MPI.COMM_WORLD.size and s["status"] == "completed"
    assert s["geometry"] == "windows"
    assert st["outcome"] == "separated" and len(s["events"]) == 6
    assert "the cut-off mass is held in equilibrium on the path" in st["reason"]
    assert ": 5 of 112 contact points of crack 0 closed)" in st["reason"]
    assert st["factor_of_safety"] == pytest.approx(HELD_FACTOR, rel=STORED_REL)
    last = s["probes"]["mass"][-1]
    assert (last["stage"], last["step"]) == ("static", 9) and len(steps) == 10
    assert last["displacement"] == pytest.approx(HELD_MASS, rel=STORED_REL)


def test_the_sliding_mass_fails_on_every_rank_as_on_one():
    statuses, s, steps = run_on_all_ranks(SLIDES, "cut")
    st = s["static"]
    assert statuses == [1] * MPI.COMM_WORLD.size and s["status"] == "failed"
    assert s["error"].startswith("no static equilibrium: part 2 of body 'domain' near "
                                 "(22.69, 10.73) slides along (0.8594, -0.5112)")
    assert "factor of safety 0.307 (rigid block)" in s["error"]
    assert st["outcome"] == "failed" and st["separated"] and len(s["events"]) == 4
    assert st["critical_water_level"] == 15.5
    assert st["factor_of_safety"] == pytest.approx(SLIDES_FACTOR, rel=STORED_REL)
    assert len(steps) == st["steps"] == 10

"""Run with mpirun -n 2: the joint laws per crack and per pair of bodies give the one-rank
answer on two ranks (the static stage's shared geometry, the dynamic stage), and a bad
[[interfaces]] ends every rank with exit 2."""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])
from petsc4py import PETSc  # noqa: E402

from pmm.verify import builders as B  # noqa: E402

#: tests/test_joints.py's two cracks: crack 0 (phi 10, its own law) slips, crack 1 (phi 40,
#: [joints]) sticks
TWO_CRACKS = B.two_cracks_scene(10.0, 40.0, probe=True)


def run_on_all_ranks(text: str, name: str):
    """(exit status, summary or None, probes.csv rows or None) of the command line on every
    rank of the world."""
    from pmm import cli

    comm = PETSc.COMM_WORLD.tompi4py()
    tmp = Path(comm.bcast(tempfile.mkdtemp(prefix="pmm-joints-") if comm.rank == 0 else None))
    try:
        if comm.rank == 0:
            (tmp / f"{name}.toml").write_text(text)
        comm.barrier()
        status = cli.main([str(tmp / f"{name}.toml"), "--out", str(tmp / "out"), "--quiet"])
        summary = probes = None
        if (tmp / "out" / "summary.json").exists() and status == 0:
            summary = json.loads((tmp / "out" / "summary.json").read_text())
            if (tmp / "out" / "probes.csv").exists():
                probes = np.loadtxt(tmp / "out" / "probes.csv", delimiter=",", skiprows=1,
                                    ndmin=2)
    finally:
        comm.barrier()
        if comm.rank == 0:
            shutil.rmtree(tmp, ignore_errors=True)
    return status, summary, probes


def test_two_cracks_with_their_own_laws_give_the_one_rank_answer():
    import tomllib

    from pmm.contact.iteration import scene_law, solve_with_contact
    from pmm.discretize import discretize
    from pmm.problem import problem_from_scene
    from pmm.scene import parse_scene
    from pmm.snapshot import probe_values

    status, summary, _ = run_on_all_ranks(TWO_CRACKS, "two_cracks")
    assert status == 0
    scene = parse_scene(tomllib.loads(TWO_CRACKS), "two_cracks.toml")
    problem = problem_from_scene(scene)
    full = discretize(problem)
    ser = solve_with_contact(problem, full, PETSc.COMM_SELF, scene_law(scene, problem), 30)
    assert summary["contact"]["slip"] == ser.counts()["slip"] > 0
    assert summary["contact"]["stick"] == ser.counts()["stick"]
    assert np.all(ser.state[ser.points.crack == 1] == 1)        # the strong crack sticks
    expect = probe_values(problem, full, ser.solution, [np.array([2.0, 4.0])])[0]
    got = summary["probes"]["top"][0]["displacement"]
    scale = np.abs(expect["displacement"]).max()
    assert np.abs(np.subtract(got, expect["displacement"])).max() <= 1e-9 * scale


#: the lower and the upper block's slide at 0.2 s on one rank (python -c "from pmm.verify
#: import builders as B, solve; h = solve.run_dynamic(B.train_scene(25.0, 15.0, duration=0.2,
#: every=10**6)).history; print(B.train_slides(h)[-1])"); made on one rank inside mpirun by
#: tests/mpi/test_hygiene_serial_mpi.py. Measured again when the dynamic search came to cut
#: the slab's edges at the blocks' start corners (as the static points do): 1.2e-5 from
#: (0.03562167709280414, 0.03566172452905355) with whole edges
TRAIN_ONE_RANK = (0.035621976833854235, 0.035662146756099675)


def test_the_train_moves_alike_on_two_ranks():
    """BENCHMARKS 11's train for 0.2 s: the two ranks' slides are one rank's (a t^2 / 2 =
    0.035720 m)."""
    text = B.train_scene(25.0, 15.0, duration=0.2, every=10**6)
    status, _, probes = run_on_all_ranks(text, "train")
    assert status == 0
    assert probes.shape == (11, 16)
    np.testing.assert_allclose(B.train_slides(probes)[-1], TRAIN_ONE_RANK, rtol=1e-7)


def test_a_bad_interface_ends_every_rank_with_exit_2():
    text = B.incline_scene(20.0, blocks=2) + '[[interfaces]]\nbodies = ["base", "blok1"]\n'
    status, _, _ = run_on_all_ranks(text, "bad")
    statuses = PETSc.COMM_WORLD.tompi4py().allgather(status)
    assert statuses == [2] * PETSc.COMM_WORLD.getSize()

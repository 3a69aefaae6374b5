"""SIGTERM (or SIGINT) on a 2-rank run ends every rank, with exit status 1 and summary.json
"failed" / "interrupted", even when the interrupted rank is then held in a PETSc collective
the other rank never enters (petsc4py holds the GIL there: no Python thread or handler runs on
either rank; pmm.agree.interrupted sets a deadline outside Python)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

from runner import ROOT, start_pmm
from test_attack import LONG, _status

from pmm.agree import INTERRUPT_LIMIT

#: two ranks that each wait in a PETSc collective the other never enters, after rank 1 took
#: a SIGTERM through pmm's handler: the deadlock a rank interrupted mid-solve meets while its
#: ``finally`` blocks destroy the factored matrix
HELD = """
import os, signal
import petsc4py
petsc4py.init([])
from petsc4py import PETSc
from mpi4py import MPI
from pmm import cli
signal.signal(signal.SIGTERM, cli._interrupted)
world = PETSc.COMM_WORLD
mine = [PETSc.Vec().createMPI(4, comm=MPI.COMM_WORLD.Dup()) for _ in range(2)][world.rank]
try:
    if world.rank == 1:
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10 ** 6):
            pass
except KeyboardInterrupt:
    pass
mine.dot(mine)       # rank 0 and rank 1 on different communicators: neither ever returns
print("not reached", flush=True)
"""


def test_a_rank_held_in_a_petsc_collective_after_sigterm_still_ends(tmp_path):
    (tmp_path / "held.py").write_text(HELD)
    t0 = time.monotonic()
    r = subprocess.run(["mpirun", "-n", "2", sys.executable, "held.py"], cwd=tmp_path,
                       env=dict(os.environ, PYTHONPATH=str(ROOT)), capture_output=True,
                       text=True, timeout=INTERRUPT_LIMIT + 60)
    seconds = time.monotonic() - t0
    assert r.returncode == 1, (r.returncode, r.stderr)
    assert "not reached" not in r.stdout
    assert "pmm: interrupted by SIGTERM on rank 1" in r.stderr
    assert seconds >= INTERRUPT_LIMIT        # the deadline ended it, not anything earlier


def test_sigterm_to_one_rank_of_two_ends_the_run_interrupted(tmp_path):
    """A signal to one rank only (a user's kill, a node's agent): the other rank, waiting for
    it in a collective, is ended too; exit 1, summary.json "interrupted"."""
    (tmp_path / "long.toml").write_text(LONG)
    out = tmp_path / "out"
    for rank, delay in ((1, 0.3), (0, 2.0)):
        proc = start_pmm(["long.toml", "--out", str(out)], tmp_path, 2)
        deadline = time.monotonic() + 60
        while _status(out) != "running" and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(delay)
        assert proc.poll() is None, "the run ended before it could be interrupted"
        children = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                                  text=True).stdout.split()
        assert len(children) == 2, children
        os.kill(int(sorted(children, key=int)[rank]), signal.SIGTERM)
        _, err = proc.communicate(timeout=INTERRUPT_LIMIT + 20)
        assert proc.returncode == 1, err
        assert "Traceback" not in err and "interrupted" in err
        summary = json.loads((out / "summary.json").read_text())
        assert summary["status"] == "failed" and summary["error"].startswith("interrupted"), \
            summary["error"]

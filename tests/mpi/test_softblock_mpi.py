"""Run with mpirun -n 2: the soft block on the stiff incline (tests/test_softblock.py) stays
on two ranks as on one: the same settled start and the same probe, to round-off."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import petsc4py

petsc4py.init([])

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_joints_mpi import run_on_all_ranks  # noqa: E402
from test_softblock import soft_block  # noqa: E402

#: the probe's displacement after the static stage and at the end of the 0.5 s on one rank
#: (python -m pmm on tests/test_softblock.py's soft_block(); the settled start moves it by
#: 2.5e-7 m). Measured again when the static points between bodies came to cover the
#: contact's length exactly (36 points summing to the 0.8 m base, 33 summing to 0.79950
#: before: (-7.2747e-05, -1.12395e-04) after the static stage)
STATIC_ONE_RANK = (-6.801278115173599e-05, -0.00010996769341179107)
END_ONE_RANK = (-6.822640386450435e-05, -0.00011009899304464035)


def test_the_soft_block_stays_on_two_ranks_as_on_one():
    status, summary, _ = run_on_all_ranks(soft_block(), "soft")
    assert status == 0
    start = summary["dynamic"]["start"]
    assert start["settled"] and start["out_of_balance_static"] < 1e-3
    assert summary["warnings"] == []
    rows = summary["probes"]["c"]
    scale = np.abs(STATIC_ONE_RANK).max()
    assert np.abs(np.subtract(rows[0]["displacement"], STATIC_ONE_RANK)).max() < 1e-9 * scale
    assert np.abs(np.subtract(rows[-1]["displacement"], END_ONE_RANK)).max() < 1e-7 * scale

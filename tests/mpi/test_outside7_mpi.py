"""Run with mpirun -n 2: outside checks of the seventh pass on two ranks give the one-rank
answers. The closed crack under compression and shear of tests/test_outside7_closed_crack.py
at 30 degrees with cohesion (its K_II at both tips), and the two blocks of
tests/test_outside7_incline.py that part on the incline (slow: their probes after 0.5 s). The
one-rank values were measured with `python -m pmm` on the same scenes.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_joints_mpi import run_on_all_ranks  # noqa: E402
from test_outside7_closed_crack import plate  # noqa: E402
from test_outside7_incline import incline  # noqa: E402

#: K_II of the two tips on one rank
K_II_ONE_RANK = (-59401.93684001889, -59809.707344325274)
#: the probes' displacement after 0.5 s on one rank
PROBES_ONE_RANK = {"b0": (-0.28452857654991415, -0.16432076632757306),
                   "b1": (-0.10210751044601829, -0.05900494752406908)}


def test_closed_crack_with_cohesion_on_two_ranks_as_on_one():
    status, summary, _ = run_on_all_ranks(plate(30.0, 0.0, 1.0e4), "shear7")
    assert status == 0
    got = [t["K_II"] for t in summary["tips"]]
    np.testing.assert_allclose(got, K_II_ONE_RANK, rtol=1e-9)
    assert all(t["closed"] for t in summary["tips"])


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE7_SLOW"),
                    reason="about 50 s on 2 ranks: set PMM_OUTSIDE7_SLOW=1")
def test_two_blocks_that_part_on_two_ranks_as_on_one():
    status, summary, _ = run_on_all_ranks(incline(30.0, (15.0, 25.0)), "two")
    assert status == 0
    for name, want in PROBES_ONE_RANK.items():
        got = summary["probes"][name][-1]["displacement"]
        np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-12)

"""Run with mpirun -n 2: outside checks of the eighth pass on two ranks give the one-rank
answers. The inclined crack under biaxial load of tests/test_outside8_crack.py at 25 degrees
(K_I, K_II and T at both tips), the stiffness-damped bar of tests/test_outside8_bar.py (its
probes after 0.16 s and the damping's work), the wedge of tests/test_outside8_wedge.py pushed
by 0.5 W (a probe in it), and, slow, the two blocks of tests/test_outside8_push.py after
0.2 s of impacts. The one-rank values were measured with `python -m pmm` on the same scenes.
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
from test_outside8_bar import bar  # noqa: E402
from test_outside8_crack import CASES, plate  # noqa: E402
from test_outside8_push import SCENE as PUSH  # noqa: E402
from test_outside8_wedge import notch  # noqa: E402

#: (K_I, K_II, T) of the two tips on one rank
TIPS_ONE_RANK = ((108781.37711544648, 33270.181827852604, -44994.00607883966),
                 (109595.96515937927, 33281.16031969544, -45467.54675949176))
#: the probes' displacement after 0.16 s and the damping's work on one rank
PROBES_ONE_RANK = {"end": (0.0021125372615668986, 6.385600730473426e-10),
                   "mid": (0.000804269736642757, 6.505919220251313e-12)}
DAMPING_ONE_RANK = 5.170128068721064
#: the wedge's probe (displacement, stress) pushed by 0.5 W, on one rank
WEDGE_ONE_RANK = ((0.00022082290439122092, -0.0001277113873727009),
                  (-6172.082269148654, -10270.695005672591, 5938.035971422134))
#: the pushed blocks' probes after 0.2 s on one rank
PUSH_ONE_RANK = {"a": (0.12855149025791088, -1.166141119250468e-06),
                 "b": (0.12145302072645799, -8.456111709208695e-06)}


def test_biaxial_crack_on_two_ranks_as_on_one():
    status, summary, _ = run_on_all_ranks(plate(*CASES["25deg"]), "biax8")
    assert status == 0
    got = [(t["K_I"], t["K_II"], t["T"]) for t in summary["tips"]]
    np.testing.assert_allclose(got, TIPS_ONE_RANK, rtol=1e-8)


def test_damped_bar_on_two_ranks_as_on_one():
    status, summary, _ = run_on_all_ranks(bar("strain", 4.65e-3), "bar8")
    assert status == 0
    for name, want in PROBES_ONE_RANK.items():
        got = summary["probes"][name][-1]["displacement"]
        np.testing.assert_allclose(got, want, rtol=1e-8, atol=1e-12 * abs(want[0]))
    damping = summary["dynamic"]["energy"][-1]["damping"]
    np.testing.assert_allclose(damping, DAMPING_ONE_RANK, rtol=1e-8)


def test_wedge_in_its_notch_on_two_ranks_as_on_one():
    text = notch(0.5) + '[[probes]]\nname = "c"\npoint = [2.0, 2.3]\n'
    status, summary, _ = run_on_all_ranks(text, "notch8")
    assert status == 0
    got = summary["probes"]["c"][-1]
    np.testing.assert_allclose(got["displacement"], WEDGE_ONE_RANK[0], rtol=1e-8)
    np.testing.assert_allclose(got["stress"], WEDGE_ONE_RANK[1], rtol=1e-7)


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE8_SLOW"),
                    reason="200 dynamic steps with impacts on 2 ranks: PMM_OUTSIDE8_SLOW=1")
def test_pushed_blocks_on_two_ranks_as_on_one():
    status, summary, _ = run_on_all_ranks(PUSH, "push8")
    assert status == 0
    for name, want in PUSH_ONE_RANK.items():
        got = summary["probes"][name][-1]["displacement"]
        np.testing.assert_allclose(got[0], want[0], rtol=1e-7)
        np.testing.assert_allclose(got[1], want[1], atol=1e-9)

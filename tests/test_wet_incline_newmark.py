"""A block that slides when the water rises, under the default Newmark (average acceleration)
at a short time step: outside5's wet incline (tests/test_outside5_wet_block.py) with beta 1/4,
gamma 1/2 and dt 0.005 instead of 0.3025 / 0.6 and 0.01.

Guards the dynamic contact against schemes that cure a landing's energy gain by correcting the
forces of pairs that open or close within a step: one such (an energy-consistent normal force
with the end acceleration corrected) made this block gain 5618 J and threw it up the slope.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene
from test_outside5_wet_block import slide, wet

pytest.importorskip("petsc4py")

#: by hand (tests/test_outside5_wet_block.py): the slide's acceleration at 0.60 m of water
A_HAND = 0.10524


@pytest.fixture(scope="module")
def short_step(tmp_path_factory) -> dict:
    text = (wet(0.70, 5).replace("time_step = 0.01", "time_step = 0.005")
            .replace("beta = 0.3025", "beta = 0.25").replace("gamma = 0.6", "gamma = 0.5"))
    assert "time_step = 0.005" in text and "beta = 0.25" in text
    return run_scene(tmp_path_factory.mktemp("wet_newmark"), text, "wet")


def test_the_sliding_block_gains_no_energy(short_step):
    """Measured: the total falls from -0.599 J to -1.34 J (never above its start by more than
    4.5e-4 J of 17.8 J of the weight's work; dt 0.01: 5.3e-4 J); the block
    slides down all along."""
    e = short_step["dynamic"]["energy"]
    gravity_work = -e[-1]["gravity"] + e[0]["gravity"]
    assert gravity_work > 1.0
    assert max(r["total"] for r in e) <= e[0]["total"] + 1e-3 * gravity_work
    t, d = slide(short_step)
    assert np.all(np.diff(d) > -1e-6)


@pytest.mark.xfail(strict=True, reason="measured: average acceleration at dt 0.005 slides the "
                   "block 8.00 mm in 0.3 s against a t^2/2 = 4.74 mm (dt 0.01: 4.93, dt 0.0025: "
                   "11.95; beta 1/2, gamma 1 at dt 0.0025: 4.94): the undamped elastic slab and "
                   "block under Coulomb friction are unstable (a 65 Hz pair of their modes, "
                   "damping ratio -0.112, grows as exp(46 t)), and the shorter the step the "
                   "better average acceleration resolves it; the opt-in [dynamic] "
                   "stiffness_damping = 1e-3 cures it (tests/test_slide3_stiffness_damping.py), "
                   "off by default since it damps every vibration")
def test_the_sliding_block_follows_the_hand_calculation(short_step):
    t, d = slide(short_step)
    assert d[-1] - d[0] == pytest.approx(A_HAND * 0.3 ** 2 / 2, rel=0.1)

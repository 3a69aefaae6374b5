"""Outside checks, third pass: defects found, kept as strict expected failures so that the
fix shows (the marker must then go).

A block held by cohesion on an incline (28 degrees, a 1 m x 0.3 m block of 20 kN/m^3, so
W sin(alpha) = 2817 N/m against c x 1 m) at h = 0.05: c = 3000 stands, but c = 3300, 3600,
5000 and 8000 (1.2 to 2.8 times what holds it) fail the run with "the open-close iteration
cycles ... no state of the cycle is an equilibrium", the points at the block's downhill corner
flipping; so does phi = 20 with c = 3000. At h = 0.1 and 0.2, c = 5000 stands. More strength
must never lose the answer.
"""

from __future__ import annotations

import json

import pytest

from runner import run_cli
from test_outside3 import incline

pytest.importorskip("petsc4py")


@pytest.mark.xfail(strict=True, reason="the open-close iteration cycles on a block held by "
                   "cohesion at h = 0.05 (contact iteration)")
@pytest.mark.parametrize("phi, cohesion", [(0.0, 5.0e3), (20.0, 3.0e3)])
def test_a_block_held_by_cohesion_stands_at_a_fine_mesh(tmp_path, phi, cohesion):
    text = incline(phi, h=0.05, thick=0.3, cohesion=cohesion)
    (tmp_path / "coh.toml").write_text(text)
    done = run_cli(["coh.toml", "--out", "out", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr[-600:]        # today: exit 1, the states cycle
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"

"""A plane-strain material near incompressibility gets a warning in summary.json: the linear
covers lock there (pmm.verify.stability's cantilever at nu = 0.499: tip deflection -36 %), and
nothing else in a run would tell the user. Plane stress does not lock and gets none."""

from __future__ import annotations

import json

import numpy as np
import pytest

from runner import BOX_SCENE, run_cli

pytest.importorskip("petsc4py")


@pytest.mark.parametrize("poisson,plane,warned", [(0.3, "strain", False),
                                                  (0.489, "strain", False),
                                                  (0.495, "strain", True),
                                                  (0.495, "stress", False)])
def test_locking_warning(tmp_path, poisson, plane, warned):
    text = BOX_SCENE.replace("poisson = 0.3", f"poisson = {poisson}")
    text = text.replace('name = "box"', f'name = "box"\nplane = "{plane}"')
    (tmp_path / "box.toml").write_text(text)
    r = run_cli(["box.toml", "--out", "out", "--quiet"], tmp_path)
    assert r.returncode == 0, r.stderr
    warnings = json.loads((tmp_path / "out" / "summary.json").read_text())["warnings"]
    locking = [w for w in warnings if "lock" in w]
    assert bool(locking) == warned
    if warned:
        assert "material 'default'" in locking[0] and f"{poisson:g}" in locking[0]


def test_the_warning_tells_the_truth():
    """The figures the message quotes are what the stability case measures (h = D/12)."""
    from pmm.verify import builders as B, exact
    from pmm.verify.solve import solve

    T = B.TIMOSHENKO
    errors = []
    for nu in (0.3, 0.49):
        s = solve(B.timoshenko(1.0, nu=nu, plane="strain"))
        v = s.u_at([(T["L"] - 1e-9, 0.0)])[0, 1]
        ref = exact.timoshenko_displacement(np.array([[T["L"], 0.0]]), T["L"], T["D"], T["P"],
                                            T["E"], nu, "strain")[0, 1]
        errors.append(v / ref - 1)
    assert errors[0] == pytest.approx(-0.011, abs=0.002)
    assert errors[1] == pytest.approx(-0.071, abs=0.005)

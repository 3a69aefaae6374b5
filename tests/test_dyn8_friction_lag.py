"""[dynamic] friction_lag: its default, its range, and the resolved scene keeping it (the
physics: tests/test_wet_incline_newmark.py, docs/scene.md [dynamic] Friction lag)."""

from __future__ import annotations

import tomllib

import pytest

from pmm.scene import FRICTION_LAG, SceneError, parse_scene, scene_document
from runner import DYNAMIC_BOX_SCENE as BOX



def test_the_default_is_no_lag_and_the_resolved_scene_keeps_the_key():
    scene = parse_scene(tomllib.loads(BOX))
    assert FRICTION_LAG == 0.0 and scene.dynamic.friction_lag == 0.0
    lagged = parse_scene(tomllib.loads(BOX + "friction_lag = 0.01\n"))
    assert lagged.dynamic.friction_lag == 0.01
    assert scene_document(lagged)["dynamic"]["friction_lag"] == 0.01


def test_a_negative_lag_is_refused_naming_the_key():
    with pytest.raises(SceneError) as err:
        parse_scene(tomllib.loads(BOX + "friction_lag = -0.01\n"), "k.toml")
    assert "dynamic.friction_lag" in str(err.value) and ">= 0" in str(err.value)


def test_with_a_friction_lag_the_wet_incline_follows_the_hand_calculation(tmp_path):
    """tests/test_wet_incline_newmark.py's block (average acceleration, dt 0.005) with
    friction_lag = 0.01 s: measured 4.28 mm (dt 0.0025: 4.30; 4.74 by hand, 9.5 % more: the
    friction follows the water's drop of the normal stress at the start over t*; 7.72 / 12.1 at
    dt 0.005 / 0.0025 without the lag), its kinetic energy at 0.3 s 0.28 J, the rigid slide's
    0.31 J (1.36 J without the lag), the total energy at most 3.3e-3 J above its start (of
    8.8 J of the weight's work)."""
    import numpy as np

    from runner import run_scene
    from test_outside5_wet_block import W, slide, wet
    from test_wet_incline_newmark import A_HAND

    text = (wet(0.70, 5).replace("time_step = 0.01", "time_step = 0.005\nfriction_lag = 0.01")
            .replace("beta = 0.3025", "beta = 0.25").replace("gamma = 0.6", "gamma = 0.5"))
    s = run_scene(tmp_path, text, "wet")
    assert s["dynamic"]["steps"] == 60                  # no step cut
    t, d = slide(s)
    assert d[-1] - d[0] == pytest.approx(A_HAND * 0.3 ** 2 / 2, rel=0.12)
    e = s["dynamic"]["energy"]
    rigid = 0.5 * W / 9.81 * (A_HAND * 0.3) ** 2
    assert e[-1]["kinetic"] == pytest.approx(rigid, rel=0.2)
    gravity_work = e[0]["gravity"] - e[-1]["gravity"]
    assert max(r["total"] for r in e) <= e[0]["total"] + 1e-3 * gravity_work     # 3.3e-3 J
    print(f"slide {1e3 * (d[-1] - d[0]):.3f} mm, kinetic {e[-1]['kinetic']:.3f} J")
    assert np.all(np.diff(d) > -1e-6)

"""Friction work and energy of a slab sliding down a 30 degree incline (phi = 25) in the dynamic
stage: the slab slides at g (sin 30 - cos 30 tan 25), the friction work is mu N times the slide,
and with slightly damped Newmark (beta 0.3025, gamma 0.6) the total energy stays put.

The "friction 0.0" of the contact-cycle slab's summary is right: in its 4 steps (20 ms) every
point still sticks (184 stick, 0 slip) while the shear springs take the load up; friction work
starts once points slip. With average acceleration (0.25, 0.5) the same slab chatters on its
base; with the contact force at both ends of a step its total energy grew by 64 J in 0.3 s
(174 of 181 points open), with it at the step's end (pmm.dynamic_stage, gamma = 2 beta) the
total never rises: -9.5 J at 0.3 s, friction 813 J (docs/scene.md [dynamic]).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from runner import run_cli
from test_contact_cycle import N, S, slab_scene

ALPHA, PHI = np.radians(30.0), 25.0
ORIGIN = np.array([0.013, 0.021])       # slab_scene's
DURATION = 0.15


def scene() -> str:
    slab, base = ORIGIN + 2.0 * S + 0.3 * N, ORIGIN + 2.0 * S - 0.3 * N
    text = slab_scene(PHI, "auto")
    text = text.replace("young = 1.0e7", "young = 1.0e9")
    text = text.replace("duration = 0.02", f"duration = {DURATION}")
    text = text.replace("time_step = 0.005", "time_step = 0.005\nbeta = 0.3025\ngamma = 0.6")
    return text.replace("[joints]", f"""[[probes]]
name = "slab"
point = [{slab[0]!r}, {slab[1]!r}]
[[probes]]
name = "base"
point = [{base[0]!r}, {base[1]!r}]
[joints]""")


def test_the_sliding_slab_does_friction_work_and_keeps_its_energy(tmp_path):
    (tmp_path / "slab.toml").write_text(scene())
    res = run_cli(["slab.toml", "--out", "out", "--quiet"], tmp_path)
    assert res.returncode == 0, res.stderr[-2000:]
    s = json.loads((tmp_path / "out" / "summary.json").read_text())
    rec = {name: [r for r in s["probes"][name] if r["stage"] == "dynamic"]
           for name in ("slab", "base")}
    slide = -(np.subtract(rec["slab"][-1]["displacement"], rec["base"][-1]["displacement"]) @ S)
    g = 9.81
    a = g * (np.sin(ALPHA) - np.cos(ALPHA) * np.tan(np.radians(PHI)))
    assert slide == pytest.approx(0.5 * a * DURATION**2, rel=0.05)
    weight = 2.0e4 * 4.0 * 0.6                          # the slab: 4 m x 0.6 m
    energy = s["dynamic"]["energy"][-1]
    friction = np.tan(np.radians(PHI)) * weight * np.cos(ALPHA) * slide
    assert energy["friction"] == pytest.approx(friction, rel=0.1)
    kinetic = 0.5 * weight / g * (a * DURATION) ** 2
    assert energy["kinetic"] == pytest.approx(kinetic, rel=0.1)
    assert abs(energy["total"]) < 0.01 * energy["friction"]

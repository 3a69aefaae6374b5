"""Outside checks, fifth pass: a crack closed by the ground's weight grows in shear.

A centre crack (a = 1 m at 45 degrees, or its mirror image at 135) 4 m deep in an 8 m square
body on rollers (base fixed), nu = 0.25, 20 kN/m^3, faces with phi = 10 and no cohesion: the
overburden (80 kPa) and the lateral stress (26.7 kPa) press the faces shut and drive them to
slip (net shear 17.3 kPa at the centre), so K_I = 0 and K_II carries the tips. With the
interaction integral a closed tip kinks by the MTS shear angle, 70.53 degrees, to the side
that -K_II says: the wings turn towards the overburden, up from the upper tip and down from
the lower one (wing cracks), and the mirrored crack does the mirror image. With sampled
stress the lateral compression at r0 = 0.1 m enters the sampled field and the tips stand
(measured sigma_theta_max -6.6 and +0.5 kPa against a strength of 20 kPa), kinked the same
way.
"""

from __future__ import annotations

import numpy as np
import pytest

from runner import run_scene, toml_points

pytest.importorskip("petsc4py")


def wing(sign: float, method: str) -> str:
    b = np.radians(45.0)
    centre, e = np.array([4.0, 4.0]), np.array([np.cos(b), np.sin(b)])
    pts = lambda p: toml_points([(sign * x, y) for x, y in p])  # noqa: E731
    return f"""[scene]
name = "wing"
[mesh]
size = 0.125
origin = [{sign * 0.0113!r}, 0.0207]
[material]
young = 5.0e8
poisson = 0.25
unit_weight = 2.0e4
tensile_strength = 2.0e4
[domain]
boundary = {pts([(0, 0), (8, 0), (8, 8), (0, 8)])}
[[cracks]]
points = {pts([centre - e, centre + e])}
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
[joints]
friction_angle = 10.0
[fracture]
method = "{method}"
r0 = 0.1
growth_length = 0.375
max_events = 2
[analysis]
dynamic = "off"
"""


@pytest.fixture(scope="module")
def grown(tmp_path_factory) -> dict:
    """The interaction-integral runs, the crack at 45 (1) and at 135 degrees (-1)."""
    d = tmp_path_factory.mktemp("wings")
    return {sign: run_scene(d, wing(sign, "interaction_integral"), f"ii{sign:+.0f}")
            for sign in (1.0, -1.0)}


def test_closed_tips_grow_wings_towards_the_overburden(grown):
    """Step 1: both tips, closed (K_I = 0), K_II -32.6 (lower) and -26.6 (upper) kPa m^0.5,
    grow by 70.53 degrees from their directions: the lower wing at -64.47, the upper at
    115.53; the mirror image -115.53 and 64.47 with K_II of the other sign."""
    for sign, s in grown.items():
        assert s["static"]["outcome"] == "max_events"
        first = sorted([e for e in s["events"] if e["step"] == 1], key=lambda e: e["from"][1])
        assert len(first) == 2
        lower, upper = first
        for ev in first:
            assert ev["closed"] is True and ev["K_I"] == 0.0
            assert -sign * ev["K_II"] > 2.0e4
        exp_low, exp_up = -135.0 + 70.5288, 45.0 + 70.5288
        if sign < 0:
            exp_low, exp_up = 180.0 - exp_low - 360.0, 180.0 - exp_up
        assert lower["angle_deg"] == pytest.approx(exp_low, abs=1e-3)
        assert upper["angle_deg"] == pytest.approx(exp_up, abs=1e-3)
        assert np.sin(np.radians(lower["angle_deg"])) < -0.9   # down from the lower tip
        assert np.sin(np.radians(upper["angle_deg"])) > 0.9    # up from the upper tip
    a, b = (sorted(grown[s]["events"], key=lambda e: e["from"][1]) for s in (1.0, -1.0))
    for ea, eb in zip(a, b):
        assert eb["K_II"] == pytest.approx(-ea["K_II"], rel=1e-5)


def test_the_mirrored_wing_tips_read_the_same(grown):
    right, left = (sorted(grown[s]["tips"], key=lambda t: t["point"][1]) for s in (1.0, -1.0))
    for a, b in zip(right, left):
        assert b["point"][0] == pytest.approx(-a["point"][0], abs=1e-9)
        assert b["K_II"] == pytest.approx(-a["K_II"], rel=5e-3)
        assert b["sigma_theta_max"] == pytest.approx(a["sigma_theta_max"], rel=5e-3)


def test_with_sampled_stress_the_compression_at_r0_holds_the_closed_tips(tmp_path):
    """Both ways: stands, the tips closed with sigma_theta_max below the strength (the
    K field alone would give 1.155 |K_II| / sqrt(2 pi r0) = 47.6 kPa at the lower tip), kinked
    by 55.8 and 58.0 degrees to the same side as the integral's 70.5, mirrored exactly."""
    runs = {sign: run_scene(tmp_path, wing(sign, "sampled_stress"), f"ss{sign:+.0f}")
            for sign in (1.0, -1.0)}
    for sign, s in runs.items():
        assert s["static"]["outcome"] == "stands" and s["events"] == []
        for tip in s["tips"]:
            assert tip["closed"] and not tip["grows"]
            assert tip["sigma_theta_max"] < tip["strength"] == 2.0e4
            assert tip["sigma_theta_max"] < 1.155 * abs(tip["K_II"]) / np.sqrt(2 * np.pi * 0.1)
            assert 45.0 < sign * tip["kink_deg"] < 70.6
            assert np.sign(tip["kink_deg"]) == -np.sign(tip["K_II"])
    a, b = (sorted(runs[s]["tips"], key=lambda t: t["point"][1]) for s in (1.0, -1.0))
    for ta, tb in zip(a, b):
        assert tb["kink_deg"] == pytest.approx(-ta["kink_deg"], abs=1e-3)
        assert tb["sigma_theta_max"] == pytest.approx(ta["sigma_theta_max"], rel=1e-4, abs=1.0)


def kinked(sign: float, gravity: float, pressure: float) -> str:
    """test_closed_tips_grow_wings' crack with its lower wing already grown (0.375 m at
    -64.47 degrees) as the scene's crack, no growth (max_events = 0)."""
    lower, upper = np.array([3.293, 3.293]), np.array([4.707, 4.707])
    w = lower + 0.375 * np.array([np.cos(np.radians(-64.47)), np.sin(np.radians(-64.47))])
    pts = lambda p: toml_points([(sign * x, y) for x, y in p])  # noqa: E731
    text = wing(sign, "interaction_integral").replace("max_events = 2", "max_events = 0")
    text = text.replace('name = "wing"\n', f'name = "wing"\ngravity = {gravity!r}\n')
    b = np.radians(45.0)
    e = np.array([np.cos(b), np.sin(b)])
    old = f"points = {pts([np.array([4.0, 4.0]) - e, np.array([4.0, 4.0]) + e])}\n"
    assert old in text
    return text.replace(old, f"points = {pts([w, lower, upper])}\npressure = {pressure!r}\n")


@pytest.mark.parametrize("case", [
    pytest.param("open", id="open: pressure, no gravity"),
    pytest.param("closed", id="closed by the weight")])
def test_a_kinked_crack_reads_the_same_mirrored(tmp_path, case):
    gravity, pressure = (0.0, 1.0e5) if case == "open" else (9.81, 0.0)
    runs = [run_scene(tmp_path, kinked(sign, gravity, pressure), f"k{sign:+.0f}")
            for sign in (1.0, -1.0)]
    assert runs[0]["contact"] == runs[1]["contact"]
    right, left = (sorted(s["tips"], key=lambda t: t["point"][1]) for s in runs)
    for a, b in zip(right, left):
        assert b["point"][0] == pytest.approx(-a["point"][0], abs=1e-9)
        assert b["K_I"] == pytest.approx(a["K_I"], rel=1e-5, abs=1.0)
        assert b["K_II"] == pytest.approx(-a["K_II"], rel=1e-3)

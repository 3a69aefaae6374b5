"""Outside checks, sixth pass: the critical water level of a rain bounded by single levels.

test_outside2_slope's 12 m slope (face 82 degrees, a 3 m tension crack, interaction integral)
with the water rising from 13 m to 16 m in 0.5 m steps reports `critical_water_level` 14.5 m.
The contract's meaning: growth first started there. So the same slope with the water standing
at one level must stand at 14.0 m and grow at 14.5 m, and, the solve before any growth holding
no history (a dry start, no parted bond yet), the single level's first solve and first event
must be the rain's at 14.5 m. Measured: 14.0 stands (the tip closed, sigma_theta_max 0.7 kPa
against 10); at 14.5 the event from (20.8135, 13.0) at -89.5916 degrees, K_I 15016.99
Pa m^0.5, the crest probe the same to the last digit as the rain's step at 14.5 m.
"""

from __future__ import annotations

import os

import pytest

from runner import run_scene
from test_outside2_slope import slope

pytest.importorskip("petsc4py")


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE6_SLOW"),
                    reason="over 10 s: set PMM_OUTSIDE6_SLOW=1 (about 35 s)")
def test_the_rain_s_critical_level_is_bounded_by_single_levels(tmp_path):
    def scene(water: str, events: int | None = None) -> str:
        text = slope(water).replace('dynamic = "auto"', 'dynamic = "off"')
        return text if events is None else text.replace(
            "[fracture]", f"[fracture]\nmax_events = {events}")

    rain = run_scene(tmp_path, scene("[water]\nlevel = 16.0\nstart_level = 13.0\n"
                                     "increments = 6\n"), "rain")
    assert rain["static"]["critical_water_level"] == 14.5
    below = run_scene(tmp_path, scene("[water]\nlevel = 14.0\n"), "below")
    assert below["static"]["outcome"] == "stands" and below["static"]["events"] == 0
    assert below["static"]["critical_water_level"] is None
    (tip,) = below["tips"]
    assert tip["sigma_theta_max"] < tip["strength"]
    at = run_scene(tmp_path, scene("[water]\nlevel = 14.5\n", events=1), "at")
    assert at["static"]["critical_water_level"] == 14.5
    (first,) = at["events"]
    same = rain["events"][0]
    for key in ("from", "to", "angle_deg", "K_I", "K_II", "T", "sigma_theta_max"):
        assert first[key] == pytest.approx(same[key], rel=1e-9, abs=1e-9), key
    level = [r for r in rain["probes"]["crest"] if r["step"] == same["step"] - 1][0]
    assert at["probes"]["crest"][0]["displacement"] == pytest.approx(level["displacement"],
                                                                     rel=1e-9)

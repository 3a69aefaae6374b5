"""The two-holes plate in pmm.verify (BENCHMARKS 9): its asymmetry on a grid that is not
point-symmetric, a few tenths of h after 12 steps per crack (0.059 m at h = 0.5)."""

from __future__ import annotations

from dataclasses import replace

from pmm.verify import cases, report


def test_two_holes_asymmetry_is_a_fraction_of_the_mesh_size():
    (b,) = [b for b in cases.BENCHMARKS if b.name.startswith("plate with two holes")]
    entry = report.run_benchmark(replace(b, quick=(0.5,)), quick=True, log=lambda s: None)
    (run,) = entry["runs"]
    assert entry["reference"] == 0.0 and run["h"] == 0.5
    assert 0.0 < run["value"] < 0.25 * 0.5
    assert run["error"] == run["value"]

"""The verification report (python -m pmm.verify): its numbers against the closed forms of two
benchmarks, written out here independently of pmm.verify, and the schema of verify.json."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from pmm.verify import builders, cases, report, stability

pytest.importorskip("petsc4py")


def benchmark(name: str) -> cases.Benchmark:
    return next(b for b in cases.BENCHMARKS if b.name == name)


def tiny(name: str, steps: tuple[float, ...]) -> dict:
    b = replace(benchmark(name), quick=steps, fem=None)
    return report.run_benchmark(b, quick=True, log=lambda s: None)


def test_gravity_column_against_its_closed_form():
    """-gamma H^2 / (2 M), M = E (1 - nu) / ((1 + nu)(1 - 2 nu)), for the registry's column."""
    E, nu, gamma, H = 1.0e7, 0.3, 2.0e4, 10.0
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    closed = -gamma * H**2 / (2 * M)
    entry = tiny("gravity column", (1.0, 0.5))
    assert entry["reference"] == pytest.approx(closed, rel=1e-14)
    for run in entry["runs"]:
        assert run["error"] == pytest.approx(run["value"] / closed - 1, rel=1e-12)
        assert abs(run["value"] / closed - 1) < 1e-3
        assert run["seconds"] > 0 and run["ranks"] == 1 and run["dt"] is None
    assert abs(entry["runs"][1]["error"]) < abs(entry["runs"][0]["error"])
    assert entry["rate"] > 1.5


def test_lame_cylinder_against_its_closed_form():
    """u_r(a) = (1 + nu) / E [(1 - 2 nu) A a + B / a], A = p a^2 / (b^2 - a^2), B = A b^2."""
    E, nu, a, b, p = 2.0e7, 0.3, 1.0, 2.0, 1.0e5
    A = p * a**2 / (b**2 - a**2)
    closed = (1 + nu) / E * ((1 - 2 * nu) * A * a + A * b**2 / a)
    entry = tiny("Lame cylinder", (0.2, 0.1))
    assert entry["reference"] == pytest.approx(closed, rel=1e-14)
    errors = [run["value"] / closed - 1 for run in entry["runs"]]
    assert abs(errors[0]) < 0.02 and abs(errors[1]) < 0.005
    assert abs(errors[1]) < abs(errors[0])
    assert [r["error"] for r in entry["runs"]] == pytest.approx(errors, rel=1e-12)


def test_rate_is_the_log_log_slope():
    h = np.array([0.4, 0.2, 0.1])
    assert report.fitted_rate(h, -3.0 * h**2) == pytest.approx(2.0)
    assert report.fitted_rate([0.1], [0.01]) is None


def test_column_peak_and_period_against_their_closed_forms():
    """Gravity at t = 0 on the confined column: the top's first lowest point is at T/2 = 2 H / c,
    c = sqrt(M g / gamma), and is twice the static settlement, gamma H^2 / M (measured at T/80:
    +1.6e-4 and +1.6e-4)."""
    E, nu, gamma, H = 1.0e7, 0.25, 19620.0, 10.0
    M = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    T = 4 * H / np.sqrt(M * 9.81 / gamma)
    peak = tiny("column, peak", (T / 40, T / 80))
    assert peak["reference"] == pytest.approx(-gamma * H**2 / M, rel=1e-12)
    assert peak["resolution"] == "dt" and peak["duration"] == pytest.approx(0.75 * T)
    for run in peak["runs"]:
        assert run["h"] is None and run["dt"] > 0
        assert run["error"] == pytest.approx(run["value"] / (-gamma * H**2 / M) - 1, rel=1e-12)
    assert abs(peak["runs"][-1]["error"]) < 1e-3
    cases.clear_solves()
    period = tiny("column, first period", (T / 80,))
    assert period["reference"] == pytest.approx(T, rel=1e-12)
    assert period["runs"][0]["value"] == pytest.approx(T, rel=2e-3)


def test_report_schema_markdown_and_plots(tmp_path):
    """verify.json has the contract's keys and types (a run is at an h or at a dt); a case
    registered without a run is listed as not run; the Markdown names every benchmark and
    case."""
    _, T, _ = builders.column_constants()
    benchmarks = [tiny("gravity column", (1.0, 0.5)), tiny("column, peak", (T / 10, T / 20))]
    picked = [c for c in stability.CASES if c.case == "Young's modulus of 1 Pa"]
    picked.append(stability.StabilityCase("unbuilt", "nothing", needs="a later stage"))
    data = {"benchmarks": benchmarks, "stability": [stability.run_case(c) for c in picked],
            "mode": "quick", "seconds": 1.0}
    report.write_json(data, tmp_path)
    loaded = json.loads((tmp_path / "verify.json").read_text())
    for b in loaded["benchmarks"]:
        assert {"name", "quantity", "reference", "source", "runs", "rate"} <= set(b)
        assert isinstance(b["reference"], float) and isinstance(b["source"], str) and b["source"]
        for r in b["runs"]:
            assert set(r) == {"h", "dt", "ranks", "value", "error", "seconds"}
            assert all(isinstance(r[k], float)
                       for k in (b["resolution"], "value", "error", "seconds"))
    assert loaded["benchmarks"][1]["runs"][0]["h"] is None
    assert isinstance(loaded["benchmarks"][1]["rate"], float)
    ran, skipped = loaded["stability"]
    assert {"case", "check", "value", "passed"} <= set(ran)
    assert ran["passed"] is True and isinstance(ran["value"], float)
    assert skipped["passed"] is None and "not run" in skipped["detail"]
    images = report.plots(loaded, tmp_path)
    text = report.markdown(loaded, images)
    assert all(b["name"] in text for b in loaded["benchmarks"])
    assert all(c["case"] in text for c in loaded["stability"])
    assert "ms a dynamic step" in text
    for img in images:
        assert (tmp_path / img).stat().st_size > 1000


def _strain(field, xy: np.ndarray, d: float = 1e-6) -> np.ndarray:
    """Voigt strain (m, 3) of a displacement field by central differences."""
    g = np.zeros((len(xy), 2, 2))
    for j in range(2):
        dx = np.zeros(2)
        dx[j] = d
        g[:, :, j] = (field(xy + dx) - field(xy - dx)) / (2 * d)
    return np.stack([g[:, 0, 0], g[:, 1, 1], g[:, 0, 1] + g[:, 1, 0]], -1)


def test_closed_forms_are_consistent():
    """The reference fields themselves: Kirsch's and Timoshenko's displacements give their
    stresses, and the Westergaard field has K_I, K_II = s sqrt(pi a) (cos^2, sin cos) beta."""
    from pmm.fem.elasticity import elastic_matrix
    from pmm.verify import exact

    E, nu, a, p = 2.0e7, 0.3, 1.0, 1.0e4
    xy = np.array([[1.3, 0.7], [0.2, 2.1], [-1.5, 1.1]])
    eps = _strain(lambda x: exact.kirsch_displacement(x, a, p, E, nu), xy)
    np.testing.assert_allclose(eps @ elastic_matrix(E, nu, "strain").T,
                               exact.kirsch_stress(xy, a, p), rtol=1e-6, atol=1e-6 * p)
    assert exact.kirsch_stress(np.array([[0.0, a]]), a, p)[0, 0] == pytest.approx(3 * p)
    L, D, P, E = 48.0, 12.0, 1000.0, 3.0e7
    xy = np.array([[5.0, 3.0], [30.0, -4.0], [47.0, 1.0]])
    eps = _strain(lambda x: exact.timoshenko_displacement(x, L, D, P, E, nu), xy)
    sigma = eps @ elastic_matrix(E, nu, "stress").T
    np.testing.assert_allclose(sigma[:, 0], -P * (L - xy[:, 0]) * xy[:, 1] / (D**3 / 12), rtol=1e-6)
    np.testing.assert_allclose(sigma[:, 2], exact.timoshenko_shear(xy[:, 1], D, P), rtol=1e-6)
    assert exact.timoshenko_displacement(np.array([[L, 0.0]]), L, D, P, E, nu)[0, 1] == \
        pytest.approx(0.0089, abs=1e-6)
    beta, r = np.radians(30.0), 1e-7
    t = np.array([np.cos(beta), np.sin(beta)])
    s = exact.crack_plate_stress(((a + r) * t)[None], (0.0, 0.0), beta, a, (0.0, 1.0, 0.0), 0.0)[0]
    Q = np.array([t, [-t[1], t[0]]])
    local = Q @ np.array([[s[0], s[2]], [s[2], s[1]]]) @ Q.T
    K = np.sqrt(2 * np.pi * r) * np.array([local[1, 1], local[0, 1]]) / np.sqrt(np.pi * a)
    np.testing.assert_allclose(K, [np.cos(beta)**2, np.sin(beta) * np.cos(beta)], rtol=1e-5)


def test_command_line_refuses_an_unusable_out(tmp_path):
    from pmm.verify.__main__ import main

    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["--quick", "--out", str(blocker / "out")]) == 2


def test_planar_failure_case_reproduces_priest():
    """BENCHMARKS 14 through the report's case: the rigid block's linear program and the closed
    form both give Priest's 1.049."""
    from pmm.verify import exact

    assert exact.hoek_bray_planar(**builders.PRIEST) == pytest.approx(1.049, abs=5e-4)
    (case,) = [c for c in stability.CASES if "BENCHMARKS 14" in c.case]
    entry = stability.run_case(case)
    assert entry["passed"], entry["detail"]
    assert abs(entry["value"]) < 1e-6


def test_page_from_an_earlier_runs_json(tmp_path):
    """--from JSON writes the page and verify.json from an earlier run without running."""
    from pmm.verify.__main__ import main

    entry = tiny("gravity column", (1.0,))
    rep = {"benchmarks": [entry], "stability": [], "mode": "quick", "seconds": 1.0}
    (tmp_path / "in.json").write_text(json.dumps(rep))
    page = tmp_path / "page.md"
    assert main(["--from", str(tmp_path / "in.json"), "--out", str(tmp_path / "o"),
                 "--docs", str(page)]) == 0
    assert "gravity column" in page.read_text()
    assert json.loads((tmp_path / "o" / "verify.json").read_text())["benchmarks"][0]["runs"] \
        == entry["runs"]
    assert main(["--from", str(tmp_path / "missing.json"), "--out", str(tmp_path / "o")]) == 2

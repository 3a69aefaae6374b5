"""Outside checks, second pass: the dynamic stage with parameters the rest of the suite does
not use (BENCHMARKS 10 at 35 and 20 degrees, 17-18 on another column), and a dynamic run
lost and restarted from its checkpoint, judged only from what ``python -m pmm`` writes
(summary.json, probes.csv, the series) against the closed forms and the uninterrupted run.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from pmm.verify import builders as B
from runner import run_cli, run_pmm

pytest.importorskip("petsc4py")

G = 9.81


def xy(points) -> str:
    return "[" + ", ".join(f"[{float(x)!r}, {float(y)!r}]" for x, y in points) + "]"


def run(tmp_path: Path, text: str, name: str, *extra: str, ranks: int = 1) -> dict:
    """Run scene ``text`` (written to ``name``.toml) into out_``name``; its summary.json."""
    (tmp_path / f"{name}.toml").write_text(text)
    args = [f"{name}.toml", "--out", f"out_{name}", "--quiet", *extra]
    done = run_pmm(args, tmp_path, ranks=ranks) if ranks > 1 else run_cli(args, tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    return json.loads((tmp_path / f"out_{name}" / "summary.json").read_text())


def history(summary: dict, probe: str) -> np.ndarray:
    """(n, 6) time, ux, uy, sxx, syy, sxy of a probe's dynamic records."""
    return np.array([[r["time"], *r["displacement"], *r["stress"]]
                     for r in summary["probes"][probe] if r["stage"] == "dynamic"])


# -- BENCHMARKS 10: a block on an incline ----------------------------------------------------------

def incline(alpha: float, phi: float, duration: float = 0.5, extra: str = "") -> str:
    """A 0.8 m x 0.5 m block (E = 2e7, 18 kN/m^3) on a stiff incline of ``alpha`` degrees
    (E = 5e9), held at its bottom, friction angle ``phi``, from rest at t = 0; the probe
    inside the block."""
    a = np.radians(alpha)
    S, N = np.array([np.cos(a), np.sin(a)]), np.array([-np.sin(a), np.cos(a)])
    o, L = np.array([0.031, -0.047]), 5.0
    A, B = o + [0.0, 0.4], o + [L, 0.4 + L * np.tan(a)]
    P = A + 0.55 * (B - A)
    block = [P, P + 0.8 * S, P + 0.8 * S + 0.5 * N, P + 0.5 * N]
    c = P + 0.4 * S + 0.125 * N
    return f"""[scene]
name = "inc"
[mesh]
size = 0.25
origin = [0.0071, 0.0133]
[materials.base]
young = 5.0e9
poisson = 0.25
unit_weight = 2.5e4
[materials.blk]
young = 2.0e7
poisson = 0.2
unit_weight = 1.8e4
[[bodies]]
name = "base"
material = "base"
boundary = {xy([o, o + [L, 0.0], B, A])}
[[bodies]]
name = "block"
material = "blk"
boundary = {xy(block)}
[[supports]]
side = "bottom"
[joints]
friction_angle = {phi!r}
[analysis]
static = false
dynamic = "on"
[dynamic]
duration = {duration!r}
time_step = 0.01
beta = 0.3025
gamma = 0.6
[output]
every = 10
{extra}
[[probes]]
name = "c"
point = [{c[0]!r}, {c[1]!r}]
"""


def slid(h: np.ndarray, alpha: float) -> np.ndarray:
    a = np.radians(alpha)
    return -(h[:, 1:3] @ [np.cos(a), np.sin(a)])


def closed_form_slide(alpha: float, phi: float, t: np.ndarray) -> np.ndarray:
    a, mu = np.radians(alpha), np.tan(np.radians(phi))
    return G * (np.sin(a) - np.cos(a) * mu) * t**2 / 2


def test_block_slides_down_the_incline_as_the_closed_form(tmp_path):
    """d(t) = g (sin a - cos a tan phi) t^2 / 2 at every step, alpha = 20, phi = 10: measured
    at t = 0.5 s 0.21621 of 0.21622 m (-3e-5; at 35/15, the restart test's block, 0.43418 of
    0.43420 m)."""
    alpha, phi = 20.0, 10.0
    s = run(tmp_path, incline(alpha, phi), "inc")
    h = history(s, "c")
    assert len(h) == 51 and h[-1, 0] == pytest.approx(0.5)
    exact = closed_form_slide(alpha, phi, h[:, 0])
    d = slid(h, alpha)
    assert d[-1] == pytest.approx(exact[-1], rel=1e-3)
    assert np.abs(d - exact).max() < 2e-3 * exact[-1]
    assert s["dynamic"]["energy"][-1]["friction"] > 0


def test_restart_of_a_sliding_block_ends_as_the_uninterrupted_run(tmp_path):
    """A run whose steps after its last checkpoint are lost (its directory as it stood) and
    restarted with --restart, on 1 rank: the probe history, probes.csv and the energy records
    are the uninterrupted run's bit for bit; the contact state (slipping points) is in the
    checkpoint."""
    s = run(tmp_path, incline(35.0, 15.0, 0.3, "checkpoint_every = 7"), "ck")
    h = history(s, "c")
    exact = closed_form_slide(35.0, 15.0, h[:, 0])
    assert np.abs(slid(h, 35.0) - exact).max() < 2e-3 * exact[-1]
    out = tmp_path / "out_ck"
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == ["step_000021",
                                                                       "step_000028"]
    shutil.copytree(out, tmp_path / "lost")
    done = run_cli(["ck.toml", "--restart", "lost", "--quiet"], tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    r = json.loads((tmp_path / "lost" / "summary.json").read_text())
    assert r["status"] == "completed"
    assert r["restarts"] == [{"step": 28, "time": pytest.approx(0.28), "checkpoint":
                              "step_000028", "ranks_before": 1, "ranks": 1}]
    assert np.array_equal(history(r, "c"), history(s, "c"))
    assert (tmp_path / "lost" / "probes.csv").read_text() == (out / "probes.csv").read_text()
    assert r["dynamic"]["energy"] == s["dynamic"]["energy"]


# -- BENCHMARKS 17-18: a confined column -----------------------------------------------------------

E, NU, GAMMA, RHO, H = 3.0e7, 0.25, 2.0e4, 2100.0, 8.0
M = E * (1 - NU) / ((1 + NU) * (1 - 2 * NU))
T1 = 4 * H / np.sqrt(M / RHO)


def column(dt: float, duration: float, checkpoint: int = 0) -> str:
    """17's column, 8 m high, 1.2 m wide, its base at y = -1, the grid shifted; gravity
    applied at t = 0 from rest."""
    return B.sudden_column_scene(E, NU, GAMMA, RHO, H, duration, dt, 20, x=(0.3, 1.5),
                                 base=-1.0, origin=(0.021, 0.043), name="col",
                                 probes={"top": (0.9, H - 1.0), "mid": (0.9, 3.0)},
                                 checkpoint_every=checkpoint)


def test_column_under_sudden_gravity_then_restarted_on_two_ranks(tmp_path):
    """BENCHMARKS 18 at dt = T1 / 80: the top reaches twice the static settlement
    gamma H^2 / (2 M) at T1 / 2 (measured -0.035560 of -0.035556 m, +1.3e-4) and is back at
    0 at T1 (1.5e-4 of the trough). The run's directory restarted on 2 ranks from its last
    checkpoint (step 78 of 89) ends with the same probe histories to the solver's round-off
    (measured 2e-10 of each column's range), and its series holds no step of the lost run."""
    dt = T1 / 80
    s = run(tmp_path, column(dt, 1.1 * T1, checkpoint=13), "col")
    h = history(s, "top")
    i = np.argmin(h[:, 2])
    assert h[i, 2] == pytest.approx(-GAMMA * H**2 / M, rel=2e-3)
    assert h[i, 0] == pytest.approx(T1 / 2, abs=1.01 * dt)
    late = h[:, 0] > 0.75 * T1
    j = np.argmax(h[late, 2])
    assert h[late][j, 0] == pytest.approx(T1, abs=1.01 * dt)
    assert abs(h[late][j, 2]) < 3e-3 * abs(h[i, 2])
    shutil.copytree(tmp_path / "out_col", tmp_path / "lost")
    done = run_pmm(["col.toml", "--restart", "lost", "--quiet"], tmp_path, ranks=2)
    assert done.returncode == 0, done.stderr[-2000:]
    r = json.loads((tmp_path / "lost" / "summary.json").read_text())
    assert r["restarts"][0]["step"] == 78 and r["restarts"][0]["ranks"] == 2
    for probe in ("top", "mid"):
        a, b = history(s, probe), history(r, probe)
        assert a.shape == b.shape
        assert np.all(np.abs(a - b) <= 1e-8 * np.ptp(a, axis=0) + 1e-12)
    steps = sorted(p.name for p in (tmp_path / "lost" / "col").iterdir())
    assert steps[-3:] == ["col_000005.pvtu", "col_000005_r0000.vtu", "col_000005_r0001.vtu"]
    assert "col_000004.vtu" not in steps and "col_000005.vtu" not in steps


def test_restart_refusals_name_what_differs(tmp_path):
    """--restart: a directory with no checkpoint, a scene that differs from the run's, --check
    and --out: exit 2, one line, naming the key and both values."""
    run(tmp_path, column(T1 / 20, 0.5 * T1, checkpoint=4), "col")
    (tmp_path / "empty").mkdir()
    (tmp_path / "other.toml").write_text(column(T1 / 20, 0.5 * T1, 4).replace(
        "young = 30000000.0", "young = 3.1e7"))
    cases = [(["col.toml", "--restart", "empty"], "--restart: no checkpoint in empty"),
             (["other.toml", "--restart", "out_col"],
              "other.toml: material.young: differs from the run being restarted"),
             (["col.toml", "--restart", "out_col", "--check"], "--check: not with --restart"),
             (["col.toml", "--restart", "out_col", "--out", "x"], "--out: a restart writes on")]
    for args, message in cases:
        done = run_cli(args + ["--quiet"], tmp_path)
        assert done.returncode == 2, (args, done.stderr)
        lines = done.stderr.strip().splitlines()
        assert len(lines) == 1 and message in lines[0], lines
    assert "3.1e+07 here, 3e+07 there" in run_cli(cases[1][0], tmp_path).stderr

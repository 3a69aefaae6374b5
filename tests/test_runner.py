"""The tests' in-process command line (runner.run_cli) against a real process (runner.run_pmm):
the same exit status, messages and outputs, and nothing carried from one run to the next."""

from __future__ import annotations

import json
import os
import signal

import pytest
from runner import BOX_SCENE, run_cli, run_pmm

CASES = [
    ("completes", BOX_SCENE + '[[probes]]\nname = "p"\npoint = [5.0, 5.0]\n', [], 0),
    ("solver gives up", BOX_SCENE + '[solver]\nksp_type = "cg"\npc_type = "none"\n'
     'ksp_max_it = 1\n', [], 1),
    ("scene error", BOX_SCENE.replace("young = 1.0e7", "young = -1.0"), [], 2),
    ("bad option", BOX_SCENE, ["-ksp_type", "nonexistent"], 2),
]


def _summary(path) -> dict:
    s = json.loads(path.read_text())
    for key in ("timings", "run", "started", "finished"):
        s.pop(key, None)
    return s


@pytest.mark.parametrize("case,text,extra,status", CASES, ids=[c[0] for c in CASES])
def test_in_process_run_equals_a_process(tmp_path, case, text, extra, status):
    (tmp_path / "box.toml").write_text(text)
    outs = {}
    for name, runner in (("process", run_pmm), ("in", run_cli)):
        r = runner(["box.toml", "--out", f"out_{name}", *extra], tmp_path)
        assert r.returncode == status, r.stderr
        outs[name] = r
    assert outs["in"].stderr.replace("out_in", "out_process") == outs["process"].stderr
    if status != 2:
        a = _summary(tmp_path / "out_process" / "summary.json")
        b = _summary(tmp_path / "out_in" / "summary.json")
        assert a == b
    # the log says the same, but for the times
    strip = lambda t: [ln.split("(")[0] for ln in t.replace("out_in", "out_process").splitlines()]  # noqa: E731
    assert strip(outs["in"].stdout) == strip(outs["process"].stdout)


def test_nothing_is_carried_from_one_run_to_the_next(tmp_path):
    """Command-line options, the output lock, the signal handlers, the working directory and
    the options database of the tests are as before a run."""
    from petsc4py import PETSc

    (tmp_path / "box.toml").write_text(BOX_SCENE)
    before = PETSc.Options().getAll()
    handler, cwd = signal.getsignal(signal.SIGINT), os.getcwd()
    r = run_cli(["box.toml", "--out", "out", "-ksp_type", "cg", "-pc_type", "jacobi",
                 "-ksp_view"], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "-ksp_type cg" in r.stdout and "KSP Object" in r.stdout   # PETSc's own print is caught
    assert PETSc.Options().getAll() == before
    assert signal.getsignal(signal.SIGINT) is handler and os.getcwd() == cwd
    again = run_cli(["box.toml", "--out", "out"], tmp_path)           # the lock was let go
    assert again.returncode == 0, again.stderr
    assert "direct (MUMPS LU)" in again.stdout and "-ksp_type cg" not in again.stdout
    assert "KSP Object" not in again.stdout


def test_options_read_only_at_start_are_refused(tmp_path):
    with pytest.raises(ValueError, match="run_pmm"):
        run_cli(["box.toml", "-log_view"], tmp_path)

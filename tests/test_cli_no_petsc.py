"""Without petsc4py the command line says so in one line and exits 2 (no traceback)."""

from __future__ import annotations

import subprocess
import sys

from runner import ROOT


def test_a_run_without_petsc4py_says_what_is_missing(tmp_path):
    code = ("import sys; sys.modules['petsc4py'] = None\n"
            "from pmm.cli import main\n"
            f"sys.exit(main([{str(ROOT / 'examples' / 'slope.toml')!r}, '--out', 'o']))")
    run = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"})
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "petsc4py cannot be imported" in lines[0]

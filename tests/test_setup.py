"""scripts/setup.sh makes the venv find Debian's petsc4py without scripts/env.sh: the .pth line
it writes sets PETSC_DIR at start-up when it is unset. Run here in an empty environment."""

from __future__ import annotations

import glob
import re
import subprocess
import sys

import pytest

from runner import ROOT

DEBIAN = sorted(glob.glob("/usr/lib/petscdir/petsc3.*/*-real"))


def pth_line() -> str:
    text = (ROOT / "scripts" / "setup.sh").read_text()
    m = re.search(r"<<'PTH'\n(.*?)\nPTH\n", text, re.S)
    assert m, "setup.sh writes no .pth"
    line = m.group(1)
    assert line.startswith("import ")       # site.py executes only lines that start so
    return line


@pytest.mark.skipif(not DEBIAN, reason="no Debian PETSc on this machine")
def test_pth_sets_petsc_dir_in_an_empty_environment():
    code = pth_line() + "\nimport os; print(os.environ.get('PETSC_DIR'))"
    out = subprocess.run(["env", "-i", sys.executable, "-S", "-c", code], capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out in DEBIAN


def test_pth_keeps_a_petsc_dir_that_is_set():
    code = pth_line() + "\nimport os; print(os.environ.get('PETSC_DIR'))"
    out = subprocess.run(["env", "-i", "PETSC_DIR=/opt/mine", sys.executable, "-S", "-c", code],
                         capture_output=True, text=True, check=True).stdout.strip()
    assert out == "/opt/mine"

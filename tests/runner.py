"""Running ``python -m pmm`` (or under ``mpirun``) from the tests, as a user would."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def run_pmm(args: list[str], cwd: Path, ranks: int = 1,
            timeout: float = 300) -> subprocess.CompletedProcess:
    """The command line with ``args``, on ``ranks`` MPI ranks; its exit status and output
    (subprocess.TimeoutExpired after ``timeout`` seconds: a hang)."""
    cmd = [sys.executable, "-m", "pmm", *args]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)

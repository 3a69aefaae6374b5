"""Open MPI's waiting ranks yield their core under ``python -m pmm`` (pmm.parallel.waiting),
unless the environment says otherwise; the setting is made before MPI starts."""

import os
import subprocess
import sys
from pathlib import Path

from pmm.parallel.waiting import OPEN_MPI_YIELD, yield_when_idle

ROOT = Path(__file__).resolve().parents[1]

# runs pmm's entry point with the command line's main replaced, then prints what MPI would read
# and whether MPI had started by then
ENTRY = """
import os, sys
import pmm.cli
pmm.cli.main = lambda: 0
sys.exit = lambda *a: None
import pmm.__main__
mpi_started = False
if "mpi4py.MPI" in sys.modules:
    mpi_started = sys.modules["mpi4py.MPI"].Is_initialized()
print(os.environ.get(%r), mpi_started)
""" % OPEN_MPI_YIELD


def _entry(env_value: str | None) -> str:
    env = {k: v for k, v in os.environ.items() if k != OPEN_MPI_YIELD}
    if env_value is not None:
        env[OPEN_MPI_YIELD] = env_value
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    out = subprocess.run([sys.executable, "-c", ENTRY], env=env, capture_output=True, text=True,
                         timeout=60, check=True)
    return out.stdout.split()


def test_default_is_set_and_an_environment_value_wins():
    env = {}
    yield_when_idle(env)
    assert env == {OPEN_MPI_YIELD: "1"}
    env = {OPEN_MPI_YIELD: "0"}
    yield_when_idle(env)
    assert env == {OPEN_MPI_YIELD: "0"}


def test_command_line_entry_sets_it_before_mpi_starts():
    assert _entry(None) == ["1", "False"]


def test_command_line_entry_keeps_the_environments_choice():
    assert _entry("0") == ["0", "False"]

"""Running ``python -m pmm`` (or under ``mpirun``) from the tests, as a user would.

``run_pmm`` starts a real process: for what only a process shows (no traceback on the way out,
signals, ``mpirun``, every rank ending with the same status, options PETSc reads only while it
starts). ``run_cli`` calls ``pmm.cli.main`` in the test's own process with the same arguments
and returns the same kind of result, about 2 s cheaper a run: for tests of what a run writes
and says. It isolates each run from the process around it: the PETSc options database holds
only the run's command-line options during the run and is put back afterwards, and the signal
handlers, the ``pmm`` logger, the working directory and the output lock are restored.
"""

from __future__ import annotations

import contextlib
import ctypes
import io
import logging
import json
import os
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: a 10 m x 5 m box on a fixed base, h = 1 m: the smallest scene that runs, for the tests of
#: refusals and failures to vary
BOX_SCENE = """
[scene]
name = "box"
[mesh]
size = 1.0
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[domain]
boundary = [[0, 0], [10, 0], [10, 5], [0, 5]]
[[supports]]
side = "bottom"
"""

#: BOX_SCENE's dynamic stage alone, 0.1 s from rest (a scene to try [dynamic] keys on)
DYNAMIC_BOX_SCENE = BOX_SCENE + """[analysis]
static = false
dynamic = "on"
[dynamic]
duration = 0.1
"""


#: a 4 m plate pressed by 100 kPa on its top, a 1 m crack at 30 degrees through its centre
#: (h = a/5), one event: the closed-tip scene of the command line's tests
_CLOSED_CRACK_SCENE = """
[scene]
name = "closed"
gravity = 0.0
[mesh]
size = 0.1
[material]
young = 1.0e7
poisson = 0.3
tensile_strength = 9.0e3
[domain]
boundary = [[0, 0], [4, 0], [4, 4], [0, 4]]
[[cracks]]
points = [[1.5670, 1.7500], [2.4330, 2.2500]]
[[supports]]
side = "bottom"
fix = "y"
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[loads]]
side = "top"
pressure = 1.0e5
[joints]
friction_angle = {friction_angle}
[fracture]
method = "interaction_integral"
r0 = 0.05
max_events = 1
growth_length = 0.2
"""


def closed_crack_scene(friction_angle: float) -> str:
    """The closed-crack plate with the faces' friction angle (degrees)."""
    return _CLOSED_CRACK_SCENE.format(friction_angle=friction_angle)


def run_pmm(args: list[str], cwd: Path, ranks: int = 1,
            timeout: float = 300) -> subprocess.CompletedProcess:
    """The command line with ``args``, on ``ranks`` MPI ranks; its exit status and output
    (subprocess.TimeoutExpired after ``timeout`` seconds: a hang)."""
    cmd = [sys.executable, "-m", "pmm", *args]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def start_pmm(args: list[str], cwd: Path, ranks: int = 1) -> subprocess.Popen:
    """The command line with ``args`` started on ``ranks`` MPI ranks, not waited for (to be
    interrupted, or to hold its output directory while another run tries it)."""
    cmd = [sys.executable, "-m", "pmm", *args]
    if ranks > 1:
        cmd = ["mpirun", "-n", str(ranks), *cmd]
    return subprocess.Popen(cmd, cwd=cwd, env=dict(os.environ, PYTHONPATH=str(ROOT)),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


#: PETSc options read only while PETSc starts or ends: in this process (PETSc started long ago)
#: they would do nothing, so ``run_cli`` refuses them; use ``run_pmm``
START_ONLY_OPTIONS = ("-log", "-help", "-version", "-info", "-malloc", "-memory_view",
                      "-options_left", "-on_error", "-no_signal_handler", "-debugger",
                      "-start_in_debugger", "-stop_for_debugger", "-objects_dump", "-history",
                      "-skip_petscrc", "-fp_trap", "-options_monitor")


def run_cli(args: list[str], cwd: Path, ranks: int = 1,
            timeout: float | None = None) -> subprocess.CompletedProcess:
    """``python -m pmm`` with ``args`` run in this process, as ``run_pmm`` runs it: its exit
    status and what it printed (Python's and the C libraries' output alike). On more than one
    rank it is ``run_pmm`` (mpirun starts processes); on one, ``timeout`` is not enforced."""
    if ranks != 1:
        return run_pmm(args, cwd, ranks, 300 if timeout is None else timeout)
    from pmm import cli

    _, petsc_args = cli.split_petsc(list(args))
    for arg in petsc_args:
        if arg.startswith(START_ONLY_OPTIONS) or any(c.isspace() for c in arg):
            raise ValueError(f"{arg!r} cannot be given to a run in this process; use run_pmm")
    stdout, stderr = io.StringIO(), io.StringIO()
    with _isolated(Path(cwd), petsc_args), _captured_fds() as fds, \
            contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        status = cli.main(list(args))
    return subprocess.CompletedProcess(["pmm", *args], status, stdout.getvalue() + fds[1],
                                       stderr.getvalue() + fds[2])


@contextlib.contextmanager
def _isolated(cwd: Path, petsc_args: list[str]):
    """A run's surroundings as in a fresh process: its working directory, a PETSc options
    database with only its command-line options (PETSc reads them there when it starts, which
    in this process it did long ago), default signal handling; all put back afterwards."""
    from petsc4py import PETSc

    from pmm import agree, cli

    options = PETSc.Options()
    saved_options = options.getAll()
    saved_signals = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    logger = logging.getLogger("pmm")
    saved_logger = (list(logger.handlers), logger.level, logger.propagate)
    saved_cwd = os.getcwd()
    _clear(options)
    try:
        os.chdir(cwd)
        if petsc_args and _readable_options_files(petsc_args):
            options.insertString(" ".join(petsc_args))
        yield
    finally:
        os.chdir(saved_cwd)
        for s, handler in saved_signals.items():
            signal.signal(s, handler)
        logger.handlers[:], logger.level, logger.propagate = saved_logger
        agree.disarm()
        if cli._out_lock is not None:       # the lock a process would release when it ends
            cli._out_lock.close()
            cli._out_lock = None
        _clear(options)
        for key, value in saved_options.items():
            options.setValue(key, value)


def _readable_options_files(petsc_args: list[str]) -> bool:
    """Whether PETSc could read the options files named (when it could not, cli.main refuses
    them before PETSc starts, and a process would not have started PETSc)."""
    from pmm import cli

    try:
        cli.check_options_files(petsc_args)
        return True
    except cli.UsageError:
        return False


def _clear(options) -> None:
    for key in list(options.getAll()):
        options.delValue(key)


@contextlib.contextmanager
def _captured_fds():
    """What is written to file descriptors 1 and 2 meanwhile (PETSc's and MPI's own output),
    as {1: text, 2: text} once the block ends."""
    libc = ctypes.CDLL(None)
    got: dict[int, str] = {1: "", 2: ""}
    saved, files = {}, {}
    for fd in (1, 2):
        libc.fflush(None)
        files[fd] = tempfile.TemporaryFile(mode="w+b")
        saved[fd] = os.dup(fd)
        os.dup2(files[fd].fileno(), fd)
    try:
        yield got
    finally:
        libc.fflush(None)
        for fd in (1, 2):
            os.dup2(saved[fd], fd)
            os.close(saved[fd])
            files[fd].seek(0)
            got[fd] = files[fd].read().decode(errors="replace")
            files[fd].close()


def toml_points(points) -> str:
    """A TOML array of [x, y] pairs, every float exact (repr)."""
    return "[" + ", ".join(f"[{float(x)!r}, {float(y)!r}]" for x, y in points) + "]"


def run_scene(tmp_path: Path, text: str, name: str, status: int = 0, ranks: int = 1) -> dict:
    """Run scene ``text`` (written to ``name``.toml) into out_``name`` quietly, on ``ranks``
    ranks: the exit status must be ``status``, with no traceback; its summary.json."""
    (tmp_path / f"{name}.toml").write_text(text)
    done = run_cli([f"{name}.toml", "--out", f"out_{name}", "--quiet"], tmp_path, ranks=ranks)
    assert done.returncode == status, done.stderr[-2000:]
    assert "Traceback" not in done.stderr + done.stdout
    return json.loads((tmp_path / f"out_{name}" / "summary.json").read_text())

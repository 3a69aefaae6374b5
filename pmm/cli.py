"""Command line: python -m pmm SCENE.toml [--out DIR] [--restart DIR] [--check] [--quiet]
[PETSc options].

Arguments that start with a single dash are PETSc options (with the value that follows, if it
does not start with a dash and is not the scene file); the rest are pmm's own, long options only
so that PETSc flags are never taken for abbreviations. Exit status: 0 done, 1 the run failed,
2 the scene or the command line is wrong.

A run has two phases. First everything that can be checked before any geometry is built (the
scene, --out, the memory the mesh needs, the PETSc options), by every rank on its own; then the
geometry and the solves. After each phase the ranks agree on the status (pmm.agree), so a
failure on any rank ends every rank, with the same status.
"""

from __future__ import annotations

import argparse
import io
import os
import signal
import sys
import traceback
from pathlib import Path

USAGE = ("python -m pmm SCENE.toml [--out DIR] [--restart DIR] [--check] [--quiet] "
         "[PETSc options ...]")

HELP = f"""usage: {USAGE}

Run the numerical manifold method on a scene: the static stage (solve, judge the crack tips,
grow them, repeat) and, when the scene asks for it, the dynamic stage.

arguments:
  SCENE.toml            the scene file (its format: python -m pmm --scene-reference)
  --out DIR             write the results to DIR instead of the scene's [output] dir
  --restart DIR         continue the run whose output directory is DIR from its last whole
                        checkpoint (written in the dynamic stage every [output]
                        checkpoint_every steps), writing on into DIR; the scene must be the
                        one of that run (only [output], [solver] and dynamic.duration may
                        change), the number of ranks may differ
  --check               validate the scene and the options, build the covers, print their
                        counts and exit without solving (writes nothing)
  --quiet               print nothing but errors: no progress, no warnings (the warnings
                        are in summary.json "warnings" all the same)
  --help                show this help and exit
  --version             print pmm's version and exit
  --scene-reference     print the scene reference (every key, its default and unit, the
                        outputs and the error messages) and exit
  -NAME [VALUE]         anything with a single dash is a PETSc option, e.g. -ksp_type cg
                        -pc_type gamg -ksp_monitor -log_view; the command line beats the
                        scene's [solver] table, which beats pmm's default (-ksp_type preonly
                        -pc_type lu -pc_factor_mat_solver_type mumps). A wrong type or solver
                        package is refused before the mesh is built; options that PETSc never
                        used are named in a warning at the end of the run.

exit status:
  0   the run finished (or --check, --help, --version, --scene-reference)
  1   the run failed: the message says why; summary.json has "status": "failed" and "error"
  2   the scene or the command line is wrong: one line naming the file, the TOML key (or the
      option) and what is wrong; nothing is solved

Every rank ends with the same status; a failure on one rank ends the others within seconds.
SIGINT or SIGTERM (to one rank or to all): exit 1, summary.json "failed" with "interrupted";
on several ranks every rank ends within about 10 s.
PMM_DEBUG=1 shows the traceback of an unexpected failure.
"""


class UsageError(Exception):
    pass


#: the variables an MPI launcher sets to each process's rank (Open MPI, MPICH/Hydra and Intel
#: MPI, PMIx, MVAPICH, Slurm's srun): read before MPI starts, to print once
LAUNCHER_RANK_VARIABLES = ("OMPI_COMM_WORLD_RANK", "PMIX_RANK", "PMI_RANK",
                           "MV2_COMM_WORLD_RANK", "SLURM_PROCID")


def launcher_rank() -> int:
    """This process's rank as the MPI launcher set it (0 when not launched by one): what is
    printed before MPI starts (usage errors, --help, --version) is printed by rank 0 only."""
    for name in LAUNCHER_RANK_VARIABLES:
        value = os.environ.get(name, "").strip()
        if value.isdigit():
            return int(value)
    return 0


def _say(text: str, stream=None) -> None:
    """Print ``text`` (no newline added) on rank 0 of the launch only."""
    if launcher_rank() == 0:
        print(text, end="", file=stream or sys.stdout, flush=True)


def split_petsc(argv: list[str]) -> tuple[list[str], list[str]]:
    """Separate PETSc options (single dash) from pmm's own arguments."""
    own: list[str] = []
    petsc: list[str] = []
    i = 0
    while i < len(argv):
        a = argv[i]
        if a.startswith("-") and not a.startswith("--") and len(a) > 1:
            petsc.append(a)
            nxt = argv[i + 1] if i + 1 < len(argv) else None
            if nxt is not None and not nxt.startswith("-") and not nxt.endswith(".toml"):
                petsc.append(nxt)
                i += 1
        else:
            own.append(a)
        i += 1
    return own, petsc


def parse_args(argv: list[str]) -> tuple[argparse.Namespace, list[str]]:
    own, petsc = split_petsc(argv)
    parser = argparse.ArgumentParser(prog="pmm", usage=USAGE, add_help=False, allow_abbrev=False,
                                     exit_on_error=False)
    parser.add_argument("scene", nargs="?")
    parser.add_argument("--out", metavar="DIR")
    parser.add_argument("--restart", metavar="DIR")
    parser.add_argument("--check", action="store_true")
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--help", action="store_true")
    parser.add_argument("--version", action="store_true")
    parser.add_argument("--scene-reference", action="store_true")
    try:
        args, unknown = parser.parse_known_args(own)
    except argparse.ArgumentError as err:
        raise UsageError(str(err)) from err
    if unknown:
        raise UsageError(f"unknown argument {unknown[0]!r}")
    if args.scene is None and not (args.help or args.version or args.scene_reference):
        raise UsageError("no scene file given")
    check_options_files(petsc)
    if args.out is not None and not args.out.strip():
        raise UsageError("--out: an empty directory name")
    if args.restart is not None and not args.restart.strip():
        raise UsageError("--restart: an empty directory name")
    return args, petsc


#: PETSc options that PETSc itself reads while it starts, whose errors it cannot report later
OPTIONS_FILES = ("-options_file", "-options_file_yaml")


def check_options_files(petsc_args: list[str]) -> None:
    """An options file that PETSc would fail to read at start-up (it would print its own error
    stack and stop pmm with a traceback) is a usage error naming the option and the line."""
    for k, arg in enumerate(petsc_args):
        if arg not in OPTIONS_FILES:
            continue
        name = petsc_args[k + 1] if k + 1 < len(petsc_args) else ""
        if not name or name.startswith("-"):
            raise UsageError(f"{arg}: needs a file name")
        try:
            text = Path(name).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as err:
            raise UsageError(f"{arg}: cannot read {name}: "
                             f"{getattr(err, 'strerror', None) or err}") from None
        if arg != "-options_file":
            continue
        for n, line in enumerate(text.splitlines(), 1):
            token = line.split("#", 1)[0].split()
            if token and not token[0].startswith("-") and token[0] != "alias":
                raise UsageError(f"{arg}: {name} line {n}: {token[0]!r} is not an option "
                                 "(options are written with their dash: -ksp_type cg)")
            if len(token) > 2 and token[0] != "alias":
                raise UsageError(f"{arg}: {name} line {n}: one option per line (-name value), "
                                 f"got {len(token)} words")


def petsc_names(petsc_args: list[str]) -> set[str]:
    """The option names (without the dash) given on the command line (or in its -options_file)."""
    names = {a.lstrip("-") for a in petsc_args if a.startswith("-") and len(a) > 1
             and not _is_number(a)}
    for k, arg in enumerate(petsc_args[:-1]):
        if arg == "-options_file":
            for line in Path(petsc_args[k + 1]).read_text(encoding="utf-8").splitlines():
                token = line.split("#", 1)[0].split()
                if token and token[0].startswith("-"):
                    names.add(token[0].lstrip("-"))
    return names


def _is_number(text: str) -> bool:
    try:
        float(text)
        return True
    except ValueError:
        return False


def check_out_dir(out: Path) -> str | None:
    """Why the output directory cannot be created or written, or None (creates nothing)."""
    path = out if out.is_absolute() else Path.cwd() / out
    probe = path
    while not probe.exists():
        if probe.is_symlink():
            return f"{probe} is a broken symbolic link"
        if probe.parent == probe:
            return f"no existing parent directory of {out}"
        probe = probe.parent
    if not probe.is_dir():
        what = "exists and is a file, not a directory" if probe == path else \
            f"cannot be created: {probe} is a file, not a directory"
        return f"{out} {what}"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"{out} cannot be {'written' if probe == path else 'created'}: no permission " \
               f"to write in {probe}"
    return None


#: the open lock file of this run's output directory (held until the process ends)
_out_lock = None


def lock_out_dir(out: Path) -> str | None:
    """Rank 0 takes the output directory for this run (an exclusive lock on its ``.pmm.lock``,
    released when the process ends, however it ends); why it cannot, or None. Two runs into one
    directory would overwrite each other's steps and summary."""
    global _out_lock
    import fcntl

    from mpi4py import MPI

    if MPI.COMM_WORLD.rank != 0:
        return None
    path = out / ".pmm.lock"
    try:
        handle = open(path, "a+")
    except OSError as err:
        return f"{out} cannot be written: {err.strerror or err}"
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.seek(0)
        pid = handle.read().strip()
        handle.close()
        return f"{out} is in use by another pmm run{f' (process {pid})' if pid else ''}; " \
               "wait for it or choose another directory"
    handle.seek(0)
    handle.truncate()
    handle.write(f"{os.getpid()}\n")
    handle.flush()
    _out_lock = handle
    return None


def _overwrites_scene(out: Path, name: str, scene: Path) -> str | None:
    """Why the run would overwrite its own scene file (``--out`` its directory, and the scene
    named like one of the outputs), or None."""
    for output in ("scene.toml", "summary.json", f"{name}.pvd", f"{name}_cracks.pvd"):
        target = out / output
        try:
            if target.exists() and os.path.samefile(target, scene):
                return f"{target} is the scene file itself: the run would overwrite it with " \
                       "its own output; choose another directory"
        except OSError:
            continue
    return None


def main(argv: list[str] | None = None) -> int:
    """Run pmm; returns the exit status (the same on every rank)."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args, petsc_args = parse_args(argv)
    except UsageError as err:
        _say(f"pmm: error: {err}\nusage: {USAGE}\n", sys.stderr)
        return 2
    if args.help:
        _say(HELP)
        return 0
    if args.version:
        from . import __version__
        _say(f"pmm {__version__}\n")
        return 0
    if args.scene_reference:
        from .reference import scene_reference
        _say(scene_reference())
        return 0

    try:
        import petsc4py
    except ImportError as err:
        _say(f"pmm: error: petsc4py cannot be imported ({err}): pmm needs PETSc's Python "
             "bindings (README.md: Two commands, Installing with your own PETSc; with Debian's "
             "python3-petsc4py, PETSC_DIR must be set)\n", sys.stderr)
        return 2
    try:
        petsc4py.init([sys.argv[0] if sys.argv else "pmm"] + petsc_args)
        from petsc4py import PETSc  # noqa: F401 - PETSc starts here and reads its options
    except Exception as err:  # noqa: BLE001 - PETSc has printed why; no collective yet
        _say(f"pmm: error: PETSc could not start with these options ({err}; its message is "
             f"above)\nusage: {USAGE}\n", sys.stderr)
        return 2
    from mpi4py import MPI

    from .agree import Agreement, on_interrupt
    from .log import setup_logging
    from .memory import return_freed_memory

    return_freed_memory()   # a library loaded with PETSc keeps every freed page (pmm/memory.py)
    comm = MPI.COMM_WORLD
    for sig in (signal.SIGINT, signal.SIGTERM):   # mpirun ends its ranks by SIGTERM on Ctrl-C
        signal.signal(sig, _interrupted)
    # PETSc catches SIGPIPE and aborts the job: a pager closed on the log ('| less', '| head')
    # would end the run with a PETSc error stack and summary.json left "running"
    signal.signal(signal.SIGPIPE, signal.SIG_IGN)
    stdout, sys.stdout = sys.stdout, PipeTolerant(sys.stdout)
    agreement = Agreement(comm)
    ranks_on_node = _ranks_on_node(comm)
    setup_logging(comm.rank, args.quiet)
    try:
        scene, out, status, message = None, None, 0, None
        try:
            scene, out = prepare(args, petsc_names(petsc_args), ranks_on_node)
        except BaseException as err:  # noqa: BLE001 - each rank reports, then the ranks agree
            status, message = _failure(err)
        status = agreement.settle(status, message)
        if status != 0:
            return status
        try:
            execute(args, scene, out, comm, petsc_names(petsc_args))
        except BaseException as err:  # noqa: BLE001
            status, message = _failure(err)
        return agreement.settle(status, message)
    finally:
        on_interrupt(None)
        agreement.free()
        sys.stdout.flush()
        sys.stdout = stdout


class PipeTolerant(io.TextIOBase):
    """Standard output that outlives its reader: from the first broken pipe on (the pager or
    ``head`` reading the log has gone), descriptor 1 is /dev/null and the run goes on, its
    results in the output directory as ever."""

    def __init__(self, stream):
        self.stream = stream

    def write(self, text: str) -> int:
        try:
            return self.stream.write(text)
        except BrokenPipeError:
            self._to_null()
            return len(text)

    def flush(self) -> None:
        try:
            self.stream.flush()
        except BrokenPipeError:
            self._to_null()
            self.stream.flush()

    def _to_null(self) -> None:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, self.stream.fileno())
        os.close(null)

    def fileno(self) -> int:
        return self.stream.fileno()

    def isatty(self) -> bool:
        return self.stream.isatty()

    def writable(self) -> bool:
        return True


def _interrupted(signum, frame) -> None:
    """SIGINT or SIGTERM: the run records "interrupted" in summary.json and exits 1; a second
    signal (mpirun sends SIGTERM after the terminal's SIGINT) must not break that record, and
    the agreement's watchdog still ends a rank whose partners are gone."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    from .agree import interrupted
    interrupted(signal.Signals(signum).name)     # on more than one rank: a deadline
    raise KeyboardInterrupt


def _ranks_on_node(comm) -> int:
    """How many ranks share this node's memory (collective, before anything can fail)."""
    from mpi4py import MPI

    node = comm.Split_type(MPI.COMM_TYPE_SHARED)
    n = node.size
    node.Free()
    return n


def prepare(args: argparse.Namespace, command_line: set[str], ranks_on_node: int):
    """Everything checked before the geometry, on this rank alone (no collectives)."""
    from .analysis import check_fracture, check_solvable
    from .resources import check_resources
    from .scene import SceneError, load_scene
    from .analysis import expected_unknowns
    from .log import logger
    from .solvers.options import (OptionError, apply_solver_options, check_solver_options,
                                  choose_default_solver)

    scene = load_scene(args.scene)
    out = Path(args.out) if args.out else Path(scene.output.dir)
    args.resume = None
    if args.restart is not None:
        args.resume, out = find_restart(scene, args)
    problem = check_out_dir(out) or _overwrites_scene(out, scene.name, Path(args.scene))
    if args.resume is not None and _same_file(out / "scene.toml", Path(args.scene)):
        problem = None      # the resolved scene of the run it continues: rewritten the same
    _refuse_out(args, scene, problem)
    check_solvable(scene)
    check_fracture(scene)
    check_resources(scene, ranks_on_node)
    logger.info("solver: %s", choose_default_solver(expected_unknowns(scene), scene.solver,
                                                    symmetric=scene.contact is None))
    apply_solver_options(scene.solver)
    try:
        check_solver_options(command_line, scene.solver)
    except OptionError as err:
        if err.source == "command line":
            raise UsageError(f"-{err.name}: {err.message}") from None
        if err.source == "scene":
            raise SceneError(scene.path, f"solver.{err.name}", err.message) from None
        if err.name:
            raise UsageError(f"pmm's default -{err.name}: {err.message}; choose another with "
                             f"-{err.name} or [solver] {err.name}") from None
        raise UsageError(err.message) from None
    if not args.check:      # only once every check has passed: a refused scene writes nothing
        problem = None
        try:                        # every rank: each writes its own piece of the series
            out.mkdir(parents=True, exist_ok=True)
        except OSError as err:
            problem = f"{out} cannot be created: {err.strerror or err}"
        _refuse_out(args, scene, problem or lock_out_dir(out))
    return scene, out


def _refuse_out(args: argparse.Namespace, scene, problem: str | None) -> None:
    """Refuse the output directory for ``problem`` (None: nothing to refuse), naming --out
    when the command line chose it, else the scene's ``output.dir``."""
    from .scene import SceneError

    if problem is None:
        return
    if args.out:
        raise UsageError(f"--out: {problem}")
    raise SceneError(scene.path, "output.dir", problem)


def _same_file(a: Path, b: Path) -> bool:
    try:
        return a.exists() and os.path.samefile(a, b)
    except OSError:
        return False


def find_restart(scene, args: argparse.Namespace):
    """(checkpoint, output directory) of --restart DIR: the newest whole checkpoint there, of
    this scene (UsageError or SceneError: exit 2)."""
    from .checkpoint import CheckpointError, check_scene, find

    directory = Path(args.restart)
    if args.out is not None and Path(args.out).resolve() != directory.resolve():
        raise UsageError("--out: a restart writes on into the directory it continues "
                         "(--restart DIR); leave --out out")
    if args.check:
        raise UsageError("--check: not with --restart (a restart solves)")
    if not directory.is_dir():
        raise UsageError(f"--restart: {directory} is not a directory")
    from mpi4py import MPI
    try:                            # rank 0 reads the vectors through; its choice is taken
        found = find(directory, check_vectors=MPI.COMM_WORLD.rank == 0)
    except CheckpointError as err:
        raise UsageError(f"--restart: {err}") from None
    check_scene(scene, found)
    return found, directory


def execute(args, scene, out: Path, comm, command_line: set[str]) -> None:
    """--check, or the run."""
    from .analysis import check, run

    if args.check:
        check(scene)
    else:
        run(scene, out, comm, command_line, resume=getattr(args, "resume", None))


def _failure(err: BaseException) -> tuple[int, str]:
    """Exit status and one-line message of an exception."""
    from .analysis import RunFailed
    from .scene import SceneError

    if isinstance(err, (SceneError, UsageError)):
        return 2, f"pmm: error: {err}"
    if isinstance(err, RunFailed):
        return 1, f"pmm: error: run failed: {err}"
    if isinstance(err, KeyboardInterrupt):
        return 1, "pmm: interrupted"
    if os.environ.get("PMM_DEBUG"):
        traceback.print_exc()
    text = f"{type(err).__name__}: {err}".rstrip(": ")
    if isinstance(err, MemoryError):
        text = "out of memory (MemoryError); use a larger mesh.size or more nodes"
    return 1, f"pmm: error: unexpected failure: {text} (set PMM_DEBUG=1 for a traceback)"


if __name__ == "__main__":
    sys.exit(main())

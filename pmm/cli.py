"""Command line: python -m pmm SCENE.toml [--out DIR] [--check] [--quiet] [PETSc options].

Arguments that start with a single dash are PETSc options (with the value that follows, if it
does not start with a dash and is not the scene file); the rest are pmm's own, long options only
so that PETSc flags are never taken for abbreviations. Exit status: 0 done, 1 the run failed,
2 the scene or the command line is wrong.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

USAGE = "python -m pmm SCENE.toml [--out DIR] [--check] [--quiet] [PETSc options ...]"


class UsageError(Exception):
    pass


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
    parser.add_argument("--check", action="store_true")
    parser.add_argument("--quiet", action="store_true")
    parser.add_argument("--help", action="store_true")
    parser.add_argument("--version", action="store_true")
    try:
        args, unknown = parser.parse_known_args(own)
    except argparse.ArgumentError as err:
        raise UsageError(str(err)) from err
    if unknown:
        raise UsageError(f"unknown argument {unknown[0]!r}")
    if args.scene is None and not (args.help or args.version):
        raise UsageError("no scene file given")
    return args, petsc


def main(argv: list[str] | None = None) -> int:
    """Run pmm; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args, petsc_args = parse_args(argv)
    except UsageError as err:
        print(f"pmm: error: {err}\nusage: {USAGE}", file=sys.stderr)
        return 2
    if args.help:
        print(f"usage: {USAGE}\n\nSee docs/scene.md for the scene format and the outputs.")
        return 0
    if args.version:
        from . import __version__
        print(f"pmm {__version__}")
        return 0

    import petsc4py
    petsc4py.init([sys.argv[0] if sys.argv else "pmm"] + petsc_args)
    from mpi4py import MPI

    from .analysis import RunFailed, check, run
    from .log import setup_logging
    from .scene import SceneError, load_scene

    comm = MPI.COMM_WORLD
    setup_logging(comm.rank, args.quiet)
    try:
        scene = load_scene(args.scene)
        if args.check:
            check(scene)
            return 0
        out = Path(args.out) if args.out else Path(scene.output.dir)
        run(scene, out, comm)
        return 0
    except SceneError as err:
        if comm.rank == 0:
            print(f"pmm: error: {err}", file=sys.stderr)
        return 2
    except RunFailed as err:
        if comm.rank == 0:
            print(f"pmm: error: run failed: {err}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 1


if __name__ == "__main__":
    sys.exit(main())

"""pmm's phases as PETSc log stages and events, so that ``-log_view`` shows where a run's time
goes: geometry, assembly, solve, contact, criterion, events (crack growth), output.

``phase(name)`` is a context manager and a decorator. Entering it pushes the PETSc stage
"pmm NAME" and begins the event "pmm_NAME"; PETSc's own events (KSPSolve, MatAssembly, ...)
inside it are counted in that stage. Stages are exclusive (a nested phase's time is its own),
events inclusive. Every rank must enter the same phases in the same order, as the static stage
does. Without ``-log_view`` the cost is a push and a pop.
"""

from __future__ import annotations

from contextlib import ContextDecorator

from petsc4py import PETSc

from .memory import trim

PHASES = ("geometry", "assembly", "solve", "contact", "criterion", "events", "output")

_registered: dict[str, tuple[PETSc.Log.Stage, PETSc.Log.Event]] = {}


def _log_objects(name: str) -> tuple[PETSc.Log.Stage, PETSc.Log.Event]:
    if name not in _registered:
        _registered[name] = (PETSc.Log.Stage(f"pmm {name}"), PETSc.Log.Event(f"pmm_{name}"))
    return _registered[name]


class phase(ContextDecorator):  # noqa: N801 - used like a function: `with phase("output"):`
    """The PETSc log stage and event of one of pmm's PHASES, around a block or a function."""

    def __init__(self, name: str):
        if name not in PHASES:
            raise ValueError(f"unknown phase {name!r}; one of {', '.join(PHASES)}")
        self.name = name

    def __enter__(self) -> phase:
        stage, event = _log_objects(self.name)   # registered when first used, after PETSc starts
        stage.push()
        event.begin()
        return self

    def __exit__(self, *exc) -> bool:
        stage, event = _registered[self.name]
        event.end()
        stage.pop()
        trim()      # what the phase freed leaves the process (pmm.memory)
        return False

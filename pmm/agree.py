"""Every rank ends with the same exit status, and a failure on one rank ends them all.

The ranks agree on the status (the largest) over a communicator of their own, so the agreement
never matches a collective of the run. A rank that failed waits for the others at most
``FAILURE_GRACE`` seconds: when they do not come (they wait in a collective the failed rank
never enters) it aborts the whole job with its status, so nothing hangs. A rank that fails in
the middle of the run arms a watchdog (``arm``) before it tidies up, since tidying up (the
summary's timings) is itself collective; the agreement disarms it. The message of the first
rank that failed is printed once, by rank 0. A signal (``interrupted``) also sets a deadline
that needs no Python thread, since a rank can be held where none runs.
"""

from __future__ import annotations

import faulthandler
import os
import sys
import threading
import time
from typing import Callable

import numpy as np
from mpi4py import MPI

#: seconds a failed rank waits for the others before it aborts the job
FAILURE_GRACE = 3.0
#: seconds after a SIGINT or SIGTERM on more than one rank at which the interrupted process
#: ends itself (exit 1) however it is held: past the agreement's grace and its abort
INTERRUPT_LIMIT = 2 * FAILURE_GRACE


_watchdog: threading.Timer | None = None
#: records "interrupted" in summary.json on this rank alone (set while a run runs)
_record_interrupt: Callable[[], None] | None = None
#: /dev/null, open for the deadline's stack dump (faulthandler writes to a descriptor), once
#: the deadline is set
_null = None
_deadline = False


def on_interrupt(record: Callable[[], None] | None) -> None:
    """What records an interruption of this rank alone (summary.json "failed", "interrupted"),
    called the moment a signal arrives, before anything collective; None: nothing."""
    global _record_interrupt
    _record_interrupt = record


def interrupted(name: str) -> None:
    """A SIGINT or SIGTERM (``name``) reached this rank; on more than one rank: record it now,
    say so, and set a deadline that ends this process with exit status 1 INTERRUPT_LIMIT
    seconds on, unless the ranks agree first (``disarm``).

    Why a deadline outside Python: the interrupted rank unwinds (its ``finally`` blocks destroy
    PETSc objects; a factored MUMPS matrix ends collectively) while the others may wait in a
    collective the interrupted rank left. petsc4py holds the GIL in its collectives, so neither
    the agreement's watchdog thread nor a signal handler runs on either rank: without the
    deadline (faulthandler's C thread, which needs no GIL) both would wait for ever. When one
    rank ends, mpirun ends the others."""
    global _null, _deadline
    comm = MPI.COMM_WORLD
    if comm.size == 1:
        return
    if _null is None:
        _null = open(os.devnull, "w")
    faulthandler.dump_traceback_later(INTERRUPT_LIMIT, exit=True, file=_null)
    _deadline = True
    if _record_interrupt is not None:
        try:
            _record_interrupt()
        except Exception:  # noqa: BLE001 - a record that fails must not stop the interruption
            pass
    _print(f"pmm: interrupted by {name} on rank {comm.rank}: ending every rank")


def arm(status: int, message: str, on_abort: Callable[[], None] | None = None) -> None:
    """After a failure on this rank: abort the job with ``status`` unless the ranks agree
    within FAILURE_GRACE seconds (a no-op on one rank); ``on_abort`` runs first (it records
    the failure)."""
    global _watchdog
    comm = MPI.COMM_WORLD
    if comm.size == 1 or _watchdog is not None:
        return

    def abort() -> None:
        if on_abort is not None:
            try:
                on_abort()
            except Exception:  # noqa: BLE001 - the abort must happen
                pass
        _print(f"pmm: error: {message}", f" (rank {comm.rank}; the other ranks did not respond: "
                                         "aborting)")
        comm.Abort(status)

    _watchdog = threading.Timer(FAILURE_GRACE, abort)
    _watchdog.daemon = True
    _watchdog.start()


def disarm() -> None:
    """The ranks agreed: no watchdog, no deadline."""
    global _watchdog, _deadline
    if _watchdog is not None:
        _watchdog.cancel()
        _watchdog = None
    if _deadline:
        faulthandler.cancel_dump_traceback_later()
        _deadline = False


class Agreement:
    """The exit-status agreement of one run (create it on every rank, first thing)."""

    def __init__(self, comm: MPI.Comm):
        self.comm = comm.Dup()
        self.rank, self.size = comm.rank, comm.size

    def settle(self, status: int, message: str | None) -> int:
        """The status every rank ends with (the largest); prints the first failed rank's
        message on rank 0. Collective; a failed rank aborts the job when the others do not come
        within FAILURE_GRACE seconds."""
        if self.size > 1:
            send = np.array([status], dtype=np.int64)
            final = np.zeros(1, dtype=np.int64)
            request = self.comm.Iallreduce(send, final, op=MPI.MAX)
            deadline = time.monotonic() + FAILURE_GRACE
            while not request.Test():
                if status != 0 and time.monotonic() > deadline:
                    _print(message, f" (rank {self.rank}; the other ranks did not respond: "
                                    "aborting)")
                    self.comm.Abort(status)
                time.sleep(0.01 if status else 0.05)
            disarm()
            messages = self.comm.allgather(message if status else None)
            status = int(final[0])
            message = next((m for m in messages if m), None)
        if self.rank == 0 and status != 0 and message:
            _print(message)
        return status

    def free(self) -> None:
        self.comm.Free()


def _print(message: str | None, suffix: str = "") -> None:
    if message:
        print(f"{message}{suffix}", file=sys.stderr, flush=True)

"""How a rank waits for the others: Open MPI's ranks give their core away while they poll.

Open MPI polls for messages without pause (busy waiting) unless it finds more ranks than slots,
which it tells from the ranks it starts, not from what else runs on the cores. Where other work
shares the cores, a rank waiting in a collective then keeps a core from the rank it waits for,
and the wait grows by the time slices it takes. A growth event on two ranks has about ten
collectives in 50 ms of work (the re-cut's gather, the patch's agreement, PETSc's matrix
creation and the vectors' layout), with the rank at the tip doing most of the work, and the
dynamic stage many small ones. On a 2-core machine at load 6-13 the 500k-piece event cost
0.053-0.066 of a rebuild with the waiting ranks yielding (``sched_yield`` in the polling loop;
on idle cores it returns at once) against 0.060-0.108 busy waiting, and the slope example on 2
ranks took 98-159 s instead of 262-323 (docs/scaling.md, "Waiting ranks that yield their
core"). Must be set before MPI starts (``petsc4py.init``). No PETSc here.
"""

from __future__ import annotations

import os
from typing import MutableMapping

#: Open MPI's MCA parameter, read from the environment when MPI starts: the polling loop yields
#: the processor ("mpi_yield_when_idle"; Open MPI sets it only when it sees more ranks than slots)
OPEN_MPI_YIELD = "OMPI_MCA_mpi_yield_when_idle"


def yield_when_idle(environ: MutableMapping[str, str] = os.environ) -> None:
    """Let Open MPI's waiting ranks yield their core, unless ``environ`` already says (``0``
    keeps busy waiting). Call before MPI starts; other MPI libraries ignore the variable."""
    environ.setdefault(OPEN_MPI_YIELD, "1")

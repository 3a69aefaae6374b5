"""python -m pmm SCENE.toml: see pmm.cli."""

import os
import sys

# numpy's OpenBLAS on one thread unless the environment sets it: pmm's parallelism is its MPI
# ranks, and where fewer cores are free than threads, a threaded product of two vectors of 12k
# numbers waits for its other thread (5 us alone, 250 us on average on a loaded machine; the
# dynamic stage takes thousands a second). Before numpy is first imported.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from .parallel.waiting import yield_when_idle  # noqa: E402 - before MPI starts

yield_when_idle()

from .cli import main  # noqa: E402

sys.exit(main())

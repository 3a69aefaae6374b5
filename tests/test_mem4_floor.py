"""What a run without contact loads at the start (each process's resident floor, which does
not shrink with the rank count) and the layout's index types."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from pmm.parallel.layout import build_layout


def test_no_spatial_module_at_the_start():
    """scipy.spatial (about 6 MiB resident) is loaded only where contact first needs it."""
    code = ("import sys, pmm.cli, pmm.analysis; "
            "print(int('scipy.spatial' in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "0"


def test_local_piece_covers_are_int32_on_several_ranks():
    """A rank's local piece covers (a copy on several ranks) are int32 and index the local
    covers as the int64 global ones do."""
    rng = np.random.default_rng(3)
    n = 40
    pc = np.sort(rng.integers(0, n, size=(60, 3)), axis=1)
    for rank in range(2):
        lay = build_layout(pc, n, rank, 2)
        assert lay.piece_covers.dtype == np.int32
        assert np.array_equal(lay.local_covers[lay.piece_covers], pc[lay.pieces])
        assert lay.piece_covers[:, 0].max(initial=0) < lay.n_owned   # the lowest is owned

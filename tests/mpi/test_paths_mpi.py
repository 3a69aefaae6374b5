"""Run with mpirun -n 2: BENCHMARKS 9's path pieces on the geometry shared over the ranks
(windows): a displaced grip and two tips growing in the same step that meet head on
(tests/test_paths_growth.py's scene: both stop at x = 5, as on one rank), and the DCB's offset
crack veering up by the same step as on one rank (kink +6 deg)."""

from __future__ import annotations

import json
import sys
import tempfile
import tomllib
from pathlib import Path

import numpy as np
import petsc4py
import pytest

petsc4py.init([])
from mpi4py import MPI  # noqa: E402

from pmm.analysis import run  # noqa: E402
from pmm.scene import parse_scene  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from runner import ROOT  # noqa: E402
from test_paths_growth import HEAD_ON  # noqa: E402

two_ranks = pytest.mark.skipif(MPI.COMM_WORLD.size < 2, reason="needs 2 MPI ranks")


def run_here(text: str) -> dict:
    comm = MPI.COMM_WORLD
    tmp = comm.bcast(tempfile.mkdtemp(prefix="pmm-paths-") if comm.rank == 0 else None)
    out = Path(tmp) / "out"
    run(parse_scene(tomllib.loads(text), "scene.toml"), out, comm)
    comm.Barrier()
    return json.loads((out / "summary.json").read_text())


@two_ranks
def test_head_on_cracks_meet_on_two_ranks():
    summary = run_here(HEAD_ON)
    assert summary["ranks"] == 2 and summary["geometry"] == "windows"
    left, right = (np.array(c["points"]) for c in summary["cracks"])
    assert np.allclose(left[-1], [5.0, 2.0]) and np.allclose(right[-1], [5.0, 2.0])
    assert summary["static"]["held_parts"] == 1


@two_ranks
def test_dcb_veers_the_same_on_two_ranks():
    scene = (ROOT / "examples" / "dcb.toml").read_text().replace("max_events = 8",
                                                                 "max_events = 1")
    summary = run_here(scene)
    angles = [e["angle_deg"] for e in summary["events"]]
    # one rank: 4.794421856954 deg (the largest sample is refined between the 1-degree
    # samples, so the ranks agree to round-off, 1e-11 here, not to the sample; it was
    # 4.794422178287 before the interaction integral's quadrature parts were snapped to
    # 1e-9 h, pmm.fracture.sif._triangle_quadrature)
    assert angles == pytest.approx([4.794421856954], abs=1e-8)
    path = np.array(summary["cracks"][0]["points"])
    assert path[-1, 1] > path[-2, 1] == 1.05

"""The static stage lets the last solve's solution go before it assembles and solves again:
after an event the old solution (the rank's cover values, the whole solution gathered on every
rank, its layout's tables) is on the old discretization and no longer read, and alive it would
sit beside GAMG's set-up. The two-rank side is in tests/mpi/test_mem5_release_mpi.py."""

from __future__ import annotations

import gc
import json
import sys
import weakref
from pathlib import Path

from pmm import cli
from pmm.static_stage import StaticStage

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from bench_memory import column_scene  # noqa: E402


def run_column(tmp: Path, monkeypatch, pieces: int = 3000) -> tuple[list, list]:
    """The bench's cracked column (contact on the faces, one event) through the command line;
    returns, for every solve, whether each earlier solve's solution was still alive when it
    started, and the summary."""
    solve = StaticStage._solve
    made: list[weakref.ref] = []
    alive_at_start: list[list[bool]] = []

    def watched(stage):
        gc.collect()
        alive_at_start.append([r() is not None for r in made])
        sol, contact = solve(stage)
        made.append(weakref.ref(sol))
        return sol, contact

    monkeypatch.setattr(StaticStage, "_solve", watched)
    scene = tmp / "column.toml"
    scene.write_text(column_scene(pieces, crack=True))
    assert cli.main([str(scene), "--out", str(tmp / "out"), "--quiet"]) == 0
    return alive_at_start, json.loads((tmp / "out" / "summary.json").read_text())


def test_last_solution_released_before_the_next_solve(tmp_path, monkeypatch):
    alive, summary = run_column(tmp_path, monkeypatch)
    assert len(summary["events"]) == 1 and len(alive) == 2     # a solve, an event, a solve
    assert summary["contact"]["iterations"] >= 1
    assert alive == [[], [False]]

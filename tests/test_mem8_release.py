"""What a contact solve leaves alive beside GAMG's set-up: only the bulk system it solves and
no earlier solution. Before, the open-close iteration kept the last iteration's solution (the
rank's cover values and the whole solution gathered on every rank) through the next
iteration's solve, and after an event the static stage's frame kept the destroyed system of
the old discretization (its layout and tables) through every solve of the step. The two-rank
side is in tests/mpi/test_mem8_release_mpi.py."""

from __future__ import annotations

import gc
import json
import sys
import weakref
from pathlib import Path

from pmm import cli, static_stage
from pmm.contact import iteration

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from bench_memory import column_scene  # noqa: E402


def run_column(tmp: Path, monkeypatch, pieces: int = 3000) -> tuple[list, dict]:
    """The bench's cracked column (contact on the faces, one event) through the command line;
    for every contact solve (its step, how many bulk systems built before it are still alive,
    how many earlier solutions are), and the summary."""
    systems: list[weakref.ref] = []
    solutions: list[weakref.ref] = []
    seen: list[tuple[int, int, int]] = []
    step = [-1]

    def built(make):
        def wrapped(*args, **kwargs):
            out = make(*args, **kwargs)
            systems.append(weakref.ref(out))
            return out
        return wrapped

    solve = iteration.solve_static

    def watched(*args, **kwargs):
        gc.collect()
        seen.append((step[0], sum(r() is not None for r in systems),
                     sum(r() is not None for r in solutions)))
        sol = solve(*args, **kwargs)
        solutions.append(weakref.ref(sol))
        return sol

    discretize = static_stage.StaticStage._discretize

    def counted(stage, segments):
        step[0] += 1
        return discretize(stage, segments)

    monkeypatch.setattr(static_stage, "assemble_static", built(static_stage.assemble_static))
    monkeypatch.setattr(static_stage, "reassemble_static", built(static_stage.reassemble_static))
    monkeypatch.setattr(iteration, "solve_static", watched)
    monkeypatch.setattr(static_stage.StaticStage, "_discretize", counted)
    scene = tmp / "column.toml"
    scene.write_text(column_scene(pieces, crack=True))
    assert cli.main([str(scene), "--out", str(tmp / "out"), "--quiet"]) == 0
    return seen, json.loads((tmp / "out" / "summary.json").read_text())


def check(seen: list, summary: dict) -> None:
    """Two steps around one event; the first takes more than one open-close solve; at every
    contact solve one bulk system is alive and no earlier solution."""
    assert len(summary["events"]) == 1
    steps = [s for s, _, _ in seen]
    assert steps.count(0) >= 2 and steps.count(1) >= 1, seen
    assert [(alive, sols) for _, alive, sols in seen] == [(1, 0)] * len(seen), seen


def test_one_system_and_no_old_solution_beside_a_contact_solve(tmp_path, monkeypatch):
    check(*run_column(tmp_path, monkeypatch))

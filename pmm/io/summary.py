"""summary.json: the state of a run, rewritten after every step so it is valid mid-run."""

from __future__ import annotations

import copy
import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pmm.io.vtk import write_atomic

TIMING_KEYS = ("total", "geometry", "assemble", "solve", "output")


def skeleton(scene_name: str, ranks: int) -> dict[str, Any]:
    """The initial summary: the layout of SCENE.md with nothing done yet."""
    from pmm import __version__

    return {
        "pmm_version": __version__,
        "scene": scene_name,
        "status": "running",
        "error": None,
        "ranks": int(ranks),
        "mesh": {"elements": 0, "covers": 0, "dofs": 0},
        "static": {"steps": 0, "events": 0, "separated": False},
        "dynamic": {"steps": 0, "time": 0.0},
        "bodies": 0,
        "cracks": [],
        "tips": [],
        "events": [],
        "probes": {},
        "timings": {key: 0.0 for key in TIMING_KEYS},
        "warnings": [],
    }


def to_json(value: Any) -> Any:
    """Plain JSON values: numpy scalars and arrays to Python, tuples to lists, NaN/inf to None."""
    if isinstance(value, Mapping):
        return {str(k): to_json(v) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return to_json(value.tolist())
    if isinstance(value, (list, tuple)):
        return [to_json(v) for v in value]
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Path):
        return str(value)
    return value


class Summary:
    """summary.json of SCENE.md, kept in memory and rewritten atomically on rank 0 after every
    step. Only set_timings() is collective; the other methods may be called on every rank."""

    def __init__(self, path: str | Path, scene_name: str, ranks: int, comm: Any = None) -> None:
        self.path = Path(path)
        self.comm = comm
        self.rank = 0 if comm is None else comm.rank
        self.data: dict[str, Any] = skeleton(scene_name, ranks)

    def update(self, **fields: Any) -> None:
        """Set top-level keys; a dict given for a dict key is merged into it one level deep."""
        for key, value in fields.items():
            current = self.data.get(key)
            if isinstance(current, dict) and isinstance(value, Mapping):
                current.update(copy.deepcopy(dict(value)))
            else:
                self.data[key] = copy.deepcopy(value)

    def add_probe(self, name: str, record: dict) -> None:
        """Append one record to the history of the named probe."""
        self.data["probes"].setdefault(name, []).append(copy.deepcopy(record))

    def warn(self, message: str) -> None:
        """Add a warning (small-strain validity, unused options, ...) once; it is written with
        the next write()."""
        if message not in self.data["warnings"]:
            self.data["warnings"].append(str(message))

    def warn_replacing(self, old: str | None, message: str) -> None:
        """Put ``message`` in the place of the warning ``old`` (a warning kept current as a
        stage goes on, e.g. the small-strain check's), or add it when ``old`` is not there."""
        warnings = self.data["warnings"]
        if old is not None and old in warnings:
            warnings[warnings.index(old)] = str(message)
        else:
            self.warn(message)

    def set_timings(self, timings: Mapping[str, float]) -> None:
        """Store wall times as their maximum over ranks (collective over comm)."""
        local = {str(k): float(v) for k, v in timings.items()}
        if self.comm is not None and self.comm.size > 1:
            gathered = self.comm.allgather(local)
            local = {k: max(g.get(k, 0.0) for g in gathered) for g in gathered for k in g}
        self.data["timings"].update(local)

    def text(self) -> str:
        """The JSON text of the summary."""
        return json.dumps(to_json(self.data), indent=2, allow_nan=False) + "\n"

    def write(self) -> None:
        """Rewrite the file on rank 0 (tmp file + os.replace); other ranks do nothing."""
        if self.rank == 0:
            write_atomic(self.path, self.text())

    def fail(self, message: str) -> None:
        """Mark the run failed with an error message and write."""
        self.data["status"] = "failed"
        self.data["error"] = str(message)
        self.write()

    def complete(self) -> None:
        """Mark the run completed and write."""
        self.data["status"] = "completed"
        self.write()

"""Checkpoints of the dynamic stage, and a restart from the last one.

A checkpoint is a directory ``OUT/checkpoints/step_NNNNNN`` with two files:

- ``vectors.dat``: PETSc binary, one Vec after the other, in the global numbering of the covers
  (and of the pieces, and of the contact sample points), so that any number of ranks reads it:
  u, v, a, the pieces' rotation at which the operator was last turned, the contact state per
  sample point, and the contact springs of the factored operator;
- ``state.json``: everything else: the stage's time, step, dt and counters, the geometry in use
  (the cracks after the static growth events, replayed on restart to the same discretization),
  the resolved scene it belongs to, the summary, the probe history, the series' steps, the
  order, shapes and types of the vectors and the file's SHA-256.

It is written into a temporary directory and renamed into place, so a checkpoint that exists is
complete; the last ``KEEP`` are kept. A restart (``python -m pmm SCENE.toml --restart OUT``)
takes the newest checkpoint that is whole, rebuilds the discretization, loads the state, cuts
the series back to the checkpoint's steps and continues: the same operator, factorization and
contact state as the uninterrupted run, so the same numbers.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .io.summary import to_json
from .io.vtk import write_atomic
from .scene import Scene, SceneError, scene_document

#: the version of the layout of a checkpoint
FORMAT = 1
#: the newest checkpoints kept
KEEP = 2
DIRECTORY = "checkpoints"
VECTORS = "vectors.dat"
STATE = "state.json"
_NAME = re.compile(r"^step_(\d{6,})$")
#: resolved-scene entries a restart may change: they do not change the dynamic stage's numbers
#: (the solver's options change them only to round-off)
MAY_DIFFER = ("output", "solver", "dynamic.duration")


class CheckpointError(Exception):
    """No usable checkpoint (the message says why)."""


@dataclass
class Found:
    """A whole checkpoint: its directory and state; ``skipped``: why newer ones were not used."""

    path: Path
    state: dict[str, Any]
    skipped: list[str] = field(default_factory=list)

    @property
    def step(self) -> int:
        return int(self.state["dynamic"]["step"])


# -- finding and checking ---------------------------------------------------------------------


def find(out_dir: Path, check_vectors: bool = True) -> Found:
    """The newest whole checkpoint of a run's output directory (no collectives). Raises
    CheckpointError. Without ``check_vectors`` the vectors' SHA-256 is not checked (the other
    ranks of a run: rank 0 checks, and its choice is the one taken, pmm.analysis.run)."""
    root = Path(out_dir) / DIRECTORY
    entries = sorted(((int(m.group(1)), p) for p in (root.iterdir() if root.is_dir() else ())
                      if (m := _NAME.match(p.name)) and p.is_dir()), reverse=True)
    if not entries:
        raise CheckpointError(f"no checkpoint in {out_dir} (a run writes them in the dynamic "
                              "stage with [output] checkpoint_every > 0)")
    skipped = []
    for _, path in entries:
        try:
            return Found(path, read_state(path, check_vectors), skipped)
        except CheckpointError as err:
            skipped.append(f"{path.name}: {err}")
    raise CheckpointError(f"no whole checkpoint in {root}: {skipped[0]}")


def read_state(path: Path, check_vectors: bool = True) -> dict[str, Any]:
    """The state of one checkpoint, after checking it is whole (raises CheckpointError)."""
    try:
        state = json.loads((path / STATE).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise CheckpointError(f"{STATE} is missing") from None
    except (OSError, UnicodeDecodeError, ValueError) as err:
        raise CheckpointError(f"{STATE} cannot be read ({err})") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise CheckpointError(f"{STATE} is not a pmm checkpoint of format {FORMAT}")
    for key in ("scene", "geometry", "dynamic", "arrays", "sha256", "summary", "series"):
        if key not in state:
            raise CheckpointError(f"{STATE} has no {key!r}")
    missing = [k for k in ("t", "dt", "step", "quiet", "offset", "friction_work", "iterations",
                           "energy", "history", "c0", "turned", "factorizations",
                           "back_substitutions", "penalty", "strong")
               if not isinstance(state["dynamic"], dict) or k not in state["dynamic"]]
    if missing:
        raise CheckpointError(f"{STATE} has no dynamic.{missing[0]}")
    if not check_vectors:
        return state
    try:
        digest = _sha256(path / VECTORS)
    except OSError as err:
        raise CheckpointError(f"{VECTORS} cannot be read ({err.strerror or err})") from None
    if digest != state["sha256"]:
        raise CheckpointError(f"{VECTORS} is damaged (its SHA-256 is not the one recorded)")
    return state


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 22), b""):
            h.update(block)
    return h.hexdigest()


def check_scene(scene: Scene, found: Found) -> None:
    """Refuse a scene that is not the one the checkpoint belongs to (SceneError naming the
    first key that differs); only MAY_DIFFER may change."""
    here = to_json(scene_document(scene))
    there = found.state["scene"]
    where = f"differs from the run being restarted ({found.path})"
    difference = _first_difference(there, here, "")
    if difference is not None:
        key, a, b = difference
        raise SceneError(scene.path, key, f"{where}: {_show(b)} here, {_show(a)} there")
    t = float(found.state["dynamic"]["t"])
    if scene.dynamic is not None and scene.dynamic.duration < t:
        raise SceneError(scene.path, "dynamic.duration",
                         f"{scene.dynamic.duration:g} s ends before the checkpoint's time "
                         f"{t:g} s ({found.path})")


def _first_difference(a: Any, b: Any, key: str) -> tuple[str, Any, Any] | None:
    if key in MAY_DIFFER:
        return None
    if isinstance(a, dict) and isinstance(b, dict):
        for k in list(a) + [k for k in b if k not in a]:
            sub = f"{key}.{k}" if key else k
            if k not in a or k not in b:
                return sub, a.get(k), b.get(k)
            found = _first_difference(a[k], b[k], sub)
            if found is not None:
                return found
        return None
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            found = _first_difference(x, y, f"{key}[{i}]")
            if found is not None:
                return found
        return None
    return None if a == b else (key, a, b)


def _show(value: Any) -> str:
    if value is None:
        return "absent"
    if isinstance(value, float):
        return f"{value:g}"
    text = json.dumps(value)
    return text if len(text) <= 60 else text[:57] + "..."


# -- the geometry -----------------------------------------------------------------------------


def geometry_record(problem, summary_events: list[dict]) -> dict[str, Any]:
    """What rebuilds the discretization in use: the static growth events (replayed in order,
    as the static stage re-cut the grid), the cracks they led to and the water level."""
    return {"events": [{"step": e["step"], "crack": e["crack"], "from": e["from"], "to": e["to"]}
                       for e in summary_events],
            "cracks": [{"points": np.asarray(c.points, float).tolist(), "pressure": c.pressure,
                        "water": c.water, "grow": c.grow} for c in problem.cracks],
            "water_level": problem.water_level}


def rebuild(scene: Scene, record: dict[str, Any]):
    """(problem, discretization) of a checkpoint: the scene's problem, its grid cut as the
    static stage cut it (discretize, then rediscretize per growth step), so that the covers,
    their numbering and every coordinate are those of the run."""
    from dataclasses import replace

    from .discretize import discretize, rediscretize
    from .problem import problem_from_scene

    problem = problem_from_scene(scene)
    disc = discretize(problem)
    events = record["events"]
    for step in sorted({e["step"] for e in events}):
        cracks, segments = list(problem.cracks), []
        for e in (e for e in events if e["step"] == step):
            start, end = np.asarray(e["from"], float), np.asarray(e["to"], float)
            pts = np.asarray(cracks[e["crack"]].points, float)
            pts = np.vstack([pts, end]) if np.array_equal(pts[-1], start) else np.vstack([end, pts])
            cracks[e["crack"]] = replace(cracks[e["crack"]], points=pts)
            segments.append(np.stack([start, end]))
        problem = replace(problem, cracks=cracks)
        disc, _ = rediscretize(problem, disc, segments)
    saved = [np.asarray(c["points"], float) for c in record["cracks"]]
    if len(saved) != len(problem.cracks) or not all(
            np.array_equal(a, np.asarray(c.points, float)) for a, c in zip(saved, problem.cracks)):
        raise SceneError(scene.path, "cracks", "the growth events of the checkpoint do not lead "
                         "to its cracks: it was written by another version of pmm")
    problem = replace(problem, cracks=[replace(c, pressure=r["pressure"], water=r["water"],
                                               grow=r["grow"])
                                       for c, r in zip(problem.cracks, record["cracks"])],
                      water_level=record["water_level"])
    return problem, disc


def fingerprint(disc) -> dict[str, Any]:
    """Counts and a hash of the covers of every piece: a restart must rebuild the same."""
    h = hashlib.sha256(np.ascontiguousarray(disc.pieces.tri, np.int64).tobytes())
    h.update(np.ascontiguousarray(disc.covers.piece_covers, np.int64).tobytes())
    return {"pieces": len(disc.pieces), "covers": int(disc.covers.n), "hash": h.hexdigest()}


# -- writing ----------------------------------------------------------------------------------


class Writer:
    """Writes a checkpoint of a DynamicStage every ``every`` steps (collective)."""

    def __init__(self, stage, every: int, out_dir: Path, geometry: dict[str, Any]):
        self.stage, self.every = stage, int(every)
        self.root = Path(out_dir) / DIRECTORY
        self.geometry = geometry
        self.fingerprint = fingerprint(stage.disc)
        # the run's wall seconds when the stage began, and when that was
        self._total0 = (float(stage.timings.get("total", 0.0)), time.perf_counter())

    def due(self, final: bool) -> bool:
        return self.every > 0 and not final and self.stage.step % self.every == 0

    def write(self) -> Path:
        """The checkpoint of the stage's current step (collective over the stage's ranks)."""
        from petsc4py import PETSc

        st, comm = self.stage, self.stage.comm
        name = f"step_{st.step:06d}"
        tmp = self.root / f".{name}.tmp"
        error = None
        if comm.rank == 0:
            try:
                shutil.rmtree(tmp, ignore_errors=True)
                tmp.mkdir(parents=True)
            except OSError as err:
                error = err
        _raise_on_all(comm, error, tmp)
        arrays = state_arrays(st)
        pcomm = st.solver.comm
        viewer = PETSc.Viewer().createBinary(str(tmp / VECTORS), mode="w", comm=pcomm)
        layout = {}
        for key, values in arrays.items():
            layout[key] = {"shape": list(values.shape), "dtype": values.dtype.str}
            if values.size:
                _view(viewer, values.ravel().astype(float), pcomm)
        viewer.destroy()
        comm.Barrier()
        if comm.rank == 0:
            try:
                self._finish(tmp, layout)
            except OSError as err:
                error = err
        _raise_on_all(comm, error, self.root / name)
        return self.root / name

    def _finish(self, tmp: Path, layout: dict[str, Any]) -> None:
        """Rank 0: state.json next to the vectors, then the rename that makes it whole."""
        st, comm = self.stage, self.stage.comm
        name = tmp.name[1:-len(".tmp")]
        (tmp / (VECTORS + ".info")).unlink(missing_ok=True)
        _fsync(tmp / VECTORS)
        state = {"format": FORMAT, "pmm": _version(), "ranks": comm.size,
                 "scene": to_json(scene_document(st.scene)), "geometry": self.geometry,
                 "fingerprint": self.fingerprint, "dynamic": stage_record(st),
                 "arrays": layout, "sha256": _sha256(tmp / VECTORS),
                 "series": st.outputs.series(), "summary": to_json(st.summary.data),
                 "timings": {**st.timings, "total": self._total0[0]
                             + time.perf_counter() - self._total0[1]}}
        write_atomic(tmp / STATE, json.dumps(state, allow_nan=True) + "\n")
        _fsync(tmp / STATE)
        final = self.root / name
        if final.exists():                      # a damaged one of a lost run
            shutil.rmtree(final)
        os.replace(tmp, final)
        _fsync_dir(self.root)
        self._prune(st.step)

    def _prune(self, step: int) -> None:
        """Keep the newest KEEP checkpoints up to ``step``; those after it (a lost run's, past
        the one this run restarted from) go."""
        found = sorted((int(m.group(1)), p) for p in self.root.iterdir()
                       if (m := _NAME.match(p.name)))
        kept = [p for s, p in found if s <= step][-KEEP:]
        for _, p in found:
            if p not in kept:
                shutil.rmtree(p, ignore_errors=True)


def _raise_on_all(comm, error: OSError | None, path: Path) -> None:
    """Rank 0's file error, raised on every rank (collective): the run fails alike."""
    from .solvers.static import SolverError

    message = None if error is None else f"cannot write the checkpoint {path}: " \
        f"{error.strerror or error}"
    message = comm.bcast(message, root=0) if comm.size > 1 else message
    if message is not None:
        raise SolverError(message)


def _view(viewer, values: np.ndarray, comm) -> None:
    """One Vec in the file: values given in full on every rank, each writes its share."""
    from petsc4py import PETSc

    vec = PETSc.Vec().createMPI(len(values), comm=comm)
    lo, hi = vec.getOwnershipRange()
    vec.setArray(values[lo:hi])
    vec.view(viewer)
    vec.destroy()


def _fsync(path: Path) -> None:
    with open(path, "rb") as fh:
        os.fsync(fh.fileno())


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _version() -> str:
    from . import __version__
    return __version__


def state_arrays(st) -> dict[str, np.ndarray]:
    """The arrays of the stage's state in global numbering (every rank gets them all)."""
    lay = st.solver.layout
    n_pieces = len(st.disc.pieces)
    turned = np.zeros(n_pieces)
    parts = st.comm.allgather((lay.pieces, st.turned)) if st.comm.size > 1 else \
        [(lay.pieces, st.turned)]
    for pieces, theta in parts:
        turned[pieces] = theta
    out = {"u": st.u, "v": st.v, "turned": turned}
    if st.a is not None:        # gamma != 2 beta: the stored acceleration (pmm.dynamic_stage)
        out["a"] = st.a
    c = st.contact
    if c is not None:
        out.update(contact_state=c.state, contact_sign=c.sign, contact_g_t=c.g_t,
                   contact_partner=c.partner, contact_sigma=c.sigma,
                   contact_strong=(np.zeros(0, bool) if c.strong is None else c.strong))
    f = st.solver.factored_contact
    if f is not None:
        out.update(factored_piece=f.owner_piece, factored_covers=f.covers, factored_K=f.K,
                   factored_f=f.f)
    return {k: np.asarray(v) for k, v in out.items()}


def stage_record(st) -> dict[str, Any]:
    """The stage's scalars and lists (JSON)."""
    return {"t": st.t, "dt": st.dt, "step": st.step, "quiet": st.quiet, "offset": st.offset,
            "friction_work": st.friction_work, "iterations": st.iterations,
            "energy": st.energy, "history": st.history,
            "c0": st.solver.c0, "k_scale": st.solver.k_scale,
            "damping_work": st.damping_work, "turned": st.solver.K_turn is not None,
            "factorizations": st.solver.factorizations,
            "back_substitutions": st.solver.back_substitutions,
            "penalty": st.contact.penalty_energy() if st.contact is not None else 0.0,
            "strong": st.contact is not None and st.contact.strong is not None}


# -- reading ----------------------------------------------------------------------------------


def load_arrays(found: Found, comm) -> dict[str, np.ndarray]:
    """The arrays of a checkpoint, whole on every rank of the PETSc communicator ``comm``."""
    from petsc4py import PETSc

    viewer = PETSc.Viewer().createBinary(str(found.path / VECTORS), mode="r", comm=comm)
    out = {}
    try:
        for key, spec in found.state["arrays"].items():
            shape, dtype = tuple(spec["shape"]), np.dtype(spec["dtype"])
            n = int(np.prod(shape))
            if n == 0:
                out[key] = np.zeros(shape, dtype)
                continue
            vec = PETSc.Vec().create(comm=comm)
            vec.setType(PETSc.Vec.Type.MPI)
            vec.load(viewer)
            if vec.getSize() != n:
                raise CheckpointError(f"{found.path / VECTORS}: {key} has {vec.getSize()} "
                                      f"values, {n} expected")
            scatter, full = PETSc.Scatter.toAll(vec)
            scatter.scatter(vec, full, addv=PETSc.InsertMode.INSERT_VALUES,
                            mode=PETSc.ScatterMode.FORWARD)
            out[key] = full.getArray().copy().astype(dtype).reshape(shape)
            for obj in (scatter, full, vec):
                obj.destroy()
    finally:
        viewer.destroy()
    return out


def restore(st, found: Found) -> None:
    """Put a checkpoint's state into a DynamicStage built on the rebuilt discretization
    (collective): the vectors, the counters, the contact state, the turned and factored
    operator, the probe history (probes.csv rewritten up to the checkpoint)."""
    from .solvers.static import ExtraElements

    rec = found.state["dynamic"]
    if found.state.get("fingerprint") != fingerprint(st.disc):
        raise SceneError(st.scene.path, "", f"the discretization rebuilt for the restart is not "
                         f"the one of the checkpoint ({found.path}: "
                         f"{found.state.get('fingerprint', {}).get('covers')} covers, here "
                         f"{st.disc.covers.n}): it was written by another version of pmm")
    arrays = load_arrays(found, st.solver.comm)
    if len(arrays["u"]) != st.disc.n_dofs:
        raise CheckpointError(f"{found.path}: u has {len(arrays['u'])} values for "
                              f"{st.disc.n_dofs} unknowns")
    st.u, st.v = arrays["u"], arrays["v"]
    if not st.end_contact:
        if "a" not in arrays:
            raise CheckpointError(f"{found.path}: no acceleration, which this scene's Newmark "
                                  f"(beta {st.beta:g}, gamma {st.gamma:g}) needs: the checkpoint "
                                  "was written with gamma = 2 beta")
        st.a = arrays["a"]
    st.t, st.dt, st.step, st.quiet = float(rec["t"]), float(rec["dt"]), int(rec["step"]), \
        int(rec["quiet"])
    st.friction_work, st.iterations = float(rec["friction_work"]), int(rec["iterations"])
    st.damping_work = float(rec.get("damping_work", 0.0))     # written since stiffness_damping
    st.energy = list(rec["energy"])
    st.history = [list(map(float, row)) for row in rec["history"]]
    st.turned = arrays["turned"][st.solver.layout.pieces]
    c = st.contact
    if c is not None:
        c.state[:] = arrays["contact_state"]
        c.sign[:] = arrays["contact_sign"]
        c.g_t[:] = arrays["contact_g_t"]
        c.partner[:] = arrays["contact_partner"]
        if "contact_sigma" in arrays:       # the friction lag's stress (pmm.contact.motion)
            c.sigma[:] = arrays["contact_sigma"]
        c.strong = arrays["contact_strong"].astype(bool) if rec["strong"] else None
        c._penalty = float(rec["penalty"])
        c.active = None
    if rec["turned"]:
        st.solver.turn(st.rotation.turned_stiffness(st.turned))
    if rec["c0"] is not None:
        factored = None
        if "factored_K" in arrays:
            factored = ExtraElements(arrays["factored_piece"], arrays["factored_covers"],
                                     arrays["factored_K"], arrays["factored_f"])
        st.solver.k_scale = float(rec.get("k_scale", 1.0))
        st.solver.refactor(float(rec["c0"]), factored)
    st.solver.factorizations = int(rec["factorizations"])
    st.solver.back_substitutions = int(rec["back_substitutions"])
    st.probe_rows_written = 0
    st._write_probe_csv()


def continued_summary(found: Found, summary, timings: dict[str, float], ranks: int) -> None:
    """The summary of a restarted run: the checkpoint's, running again, with a ``restarts``
    record (the step and time it continues from, the ranks before and now) and the timings
    so far."""
    import copy

    from .log import logger

    data = copy.deepcopy(found.state["summary"])
    rec = found.state["dynamic"]
    data.update(status="running", error=None, ranks=ranks)
    data.setdefault("restarts", []).append({
        "step": int(rec["step"]), "time": float(rec["t"]), "checkpoint": found.path.name,
        "ranks_before": int(found.state.get("ranks", 0)), "ranks": ranks})
    summary.data = data
    for note in found.skipped:
        message = f"restart: checkpoint {note}; the one before it is used"
        logger.warning("warning: %s", message)
        summary.warn(message)
    timings.update({k: float(v) for k, v in found.state.get("timings", {}).items()
                    if k in timings})

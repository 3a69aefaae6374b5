"""Serial solves of a Problem for the verification suite, and the values read off them.

Every case here runs on one rank (PETSc.COMM_SELF) with pmm's default direct solver, so that
the timings are comparable between cases and with the plain finite element runs.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np


def petsc():
    """PETSc, initialised without command-line options, with pmm's default solver options.
    Started here, PETSc runs on this process alone (its world is MPI's COMM_SELF): starting it
    is collective over its world, so a serial case inside mpirun, on one rank only, would wait
    there for ranks that never come."""
    import petsc4py

    if "petsc4py.PETSc" not in sys.modules:
        from mpi4py import MPI

        petsc4py.init([], comm=MPI.COMM_SELF)
    from petsc4py import PETSc

    from ..solvers.options import apply_solver_options

    apply_solver_options({})
    return PETSc


@dataclass
class Solved:
    """A problem, its discretization and the cover values (npieces, 6) of every piece."""

    problem: object
    disc: object
    piece_u: np.ndarray
    residual: float
    contact: object = None          # the ContactResult when solved with contact

    def u_at(self, xy) -> np.ndarray:
        """u (m, 2) at points (m, 2), each in the piece that holds it."""
        from ..fields import displacement_at, piece_at

        xy = np.atleast_2d(np.asarray(xy, float))
        pieces = np.array([piece_at(self.disc, p) for p in xy], dtype=np.int64)
        if np.any(pieces < 0):
            raise ValueError("a point lies outside every piece")
        return displacement_at(self.disc, pieces, self.piece_u[pieces], xy)

    def jump(self, point, normal, offset: float = 1e-6) -> np.ndarray:
        """Displacement jump (2,) across a crack at a point of it: side +normal minus -normal."""
        p, n = np.asarray(point, float), np.asarray(normal, float)
        return self.u_at([p + offset * n])[0] - self.u_at([p - offset * n])[0]

    def stress(self) -> np.ndarray:
        """Constant stress (npieces, 3) (xx, yy, xy) of every piece."""
        from ..fields import piece_stress

        return piece_stress(self.disc, self.problem.D(), np.arange(len(self.disc.pieces)),
                            self.piece_u)

    def smoothed_stress_at(self, xy) -> np.ndarray:
        """The cover-averaged stress field at points (m, 2): each cover's area-weighted mean of
        its pieces' constant stresses, interpolated by the covers' weight functions (a stress
        recovery of this suite; pmm's fracture criteria fit their own near a tip)."""
        from ..geometry.grid import barycentric

        d = self.disc
        pc = d.covers.piece_covers
        w = np.repeat(d.pieces.area, 3)
        total = np.bincount(pc.ravel(), weights=w, minlength=d.covers.n)
        s = np.repeat(self.stress(), 3, axis=0)
        sigma_c = np.stack([np.bincount(pc.ravel(), weights=w * s[:, i], minlength=d.covers.n)
                            for i in range(3)], axis=1) / total[:, None]
        xy = np.atleast_2d(np.asarray(xy, float))
        from ..fields import piece_at

        p = np.array([piece_at(d, q) for q in xy], dtype=np.int64)
        phi = barycentric(d.grid.triangle_xy(d.pieces.tri[p]), xy)
        return np.einsum("mk,mki->mi", phi, sigma_c[pc[p]])

    def tips(self, method: str = "interaction_integral", r0: float | None = None):
        """TipState of every tip, by the method of the scene's [fracture] table (with the
        converged contact state's face tractions when solved with contact)."""
        from ..fracture.tips import crack_length, evaluate_tips

        lengths = [crack_length(np.asarray(c.points, float)) for c in self.problem.cracks]
        return evaluate_tips(self.problem, self.disc, self.piece_u, method, r0, lengths,
                             self.contact)


def solve(problem) -> Solved:
    """Discretize and solve a Problem without contact on one rank."""
    PETSc = petsc()
    from ..discretize import discretize
    from ..solvers.static import solve_static

    disc = discretize(problem)
    sol = solve_static(problem, disc, PETSc.COMM_SELF, gather_all=True)
    return Solved(problem, disc, sol.all_piece_u(disc.covers.piece_covers), sol.residual)


def solve_contact(problem, law, max_iterations: int = 30) -> Solved:
    """Discretize and run the open-close iteration on one rank."""
    PETSc = petsc()
    from ..contact.iteration import solve_with_contact
    from ..discretize import discretize

    disc = discretize(problem)
    r = solve_with_contact(problem, disc, PETSc.COMM_SELF, law, max_iterations)
    u = r.solution.all_piece_u(disc.covers.piece_covers)
    return Solved(problem, disc, u, r.solution.residual, r)


def timed(fn, *args, **kwargs):
    """(fn(*args, **kwargs), wall seconds)."""
    t0 = time.perf_counter()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0


@dataclass
class Moved:
    """A dynamic run: the probe history (one row a step: time, then ux, uy, sxx, syy, sxy of
    each probe), the energy records (every ``output.every`` steps) and the summary."""

    history: np.ndarray
    energy: list[dict]
    summary: dict
    seconds: float

    @property
    def steps(self) -> int:
        return int(self.summary["dynamic"]["steps"])


def run_dynamic(scene_text: str) -> Moved:
    """Run a scene (TOML text) through pmm's stages on one rank, in this process, its outputs in
    a temporary directory; its wall time in ``seconds``."""
    summary, history, seconds = run_scene(scene_text, probes=True)
    return Moved(history, summary["dynamic"]["energy"], summary, seconds)


def run_scene(scene_text: str, probes: bool = False):
    """(summary, probe history or None, wall seconds) of a scene (TOML text) run through pmm's
    stages on one rank, in this process, its outputs in a temporary directory."""
    import json
    import logging
    import tempfile
    import tomllib
    from pathlib import Path

    petsc()
    from mpi4py import MPI

    from ..analysis import run
    from ..log import logger
    from ..scene import parse_scene

    scene = parse_scene(tomllib.loads(scene_text), "<verify>")
    level = logger.level
    logger.setLevel(logging.WARNING)
    history = None
    try:
        with tempfile.TemporaryDirectory(prefix="pmm-verify-") as tmp:
            out = Path(tmp) / "out"
            t0 = time.perf_counter()
            run(scene, out, MPI.COMM_SELF)
            seconds = time.perf_counter() - t0
            summary = json.loads((out / "summary.json").read_text())
            if probes:
                history = np.loadtxt(out / "probes.csv", delimiter=",", skiprows=1, ndmin=2)
    finally:
        logger.setLevel(level)
    return summary, history, seconds

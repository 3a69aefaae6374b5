"""Small-strain validity of a static answer: the largest strain and rotation of the pieces.

pmm is linear (small strains, small rotations): an answer whose strain or rotation goes beyond
SMALL_STRAIN_LIMIT is outside what the equations describe. The strain is constant on a piece,
so its largest principal strain and its rotation (du_y/dx - du_x/dy) / 2 come straight from the
piece's three covers.

What is measured is the deformation of the body, not the elastic singularities of its corners:
at a re-entrant corner of a body (material angle above REENTRANT_DEG) and at a crack tip the
linear elastic strain is unbounded, so the pieces there show whatever the mesh resolves of it
(the toe of examples/slope.toml: 0.0108, 0.0118, 0.0118 at h = 0.8, 0.4, 0.2 in the piece at
the corner, while beyond 2 h of it the largest strain is 0.0047-0.0065, the ground's own
0.0047). Pieces within SINGULAR_NEAR_H mesh sizes of such a point are left out of the check
(the log names the largest value there once). A stage says its findings once: a warning at the
first step beyond the limit, and one summary.json warning, kept current, with the number of
steps, the first, and the largest strain and rotation with their place and step.
"""

from __future__ import annotations

import numpy as np

from .fem.elasticity import piece_strain
from .fracture.faces import crack_ends_inside
from .log import logger

#: strain or rotation (radians) beyond which the small-strain answer is not valid
SMALL_STRAIN_LIMIT = 1e-2
#: a boundary corner whose material angle exceeds this (degrees) is re-entrant (singular)
REENTRANT_DEG = 200.0
#: pieces whose centroid lies within this many mesh sizes of a singular point are left out
SINGULAR_NEAR_H = 2.0


def strain_and_rotation(disc, pieces: np.ndarray, piece_u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest principal strain magnitude (m,) and rotation (m,) of ``pieces`` with cover
    displacements ``piece_u`` (m, 6)."""
    B = piece_strain(disc.grid, disc.pieces.tri[pieces])
    e = np.einsum("mij,mj->mi", B, piece_u)
    c = 0.5 * (e[:, 0] + e[:, 1])
    r = np.hypot(0.5 * (e[:, 0] - e[:, 1]), 0.5 * e[:, 2])
    # B's shear row holds d/dy on the x dofs and d/dx on the y dofs
    omega = 0.5 * (np.einsum("mj,mj->m", B[:, 2, 1::2], piece_u[:, 1::2])
                   - np.einsum("mj,mj->m", B[:, 2, 0::2], piece_u[:, 0::2]))
    return np.abs(c) + r, omega


def singular_points(problem) -> np.ndarray:
    """(k, 2) the points where the elastic strain is singular: the re-entrant corners of the
    bodies' rings (material angle above REENTRANT_DEG; the rings are oriented with the material
    on their left) and the crack ends that lie strictly inside a body (tips)."""
    out = []
    turn = np.radians(REENTRANT_DEG - 180.0)
    for poly in problem.bodies:
        for outer, ring in ((True, poly.exterior), *((False, r) for r in poly.interiors)):
            xy = np.asarray(ring.coords)[:-1]
            if ring.is_ccw != outer:        # the outer ring counter-clockwise, holes clockwise
                xy = xy[::-1]
            a, b = xy - np.roll(xy, 1, axis=0), np.roll(xy, -1, axis=0) - xy
            # the signed turn at each vertex: negative is a right turn, a re-entrant corner
            angle = np.arctan2(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], np.einsum("ij,ij->i", a, b))
            out.append(xy[angle < -turn])
    for k, c in enumerate(problem.cracks):
        out.append(np.asarray(c.points, float)[[0, -1]][crack_ends_inside(problem, k)])
    return np.concatenate(out) if out else np.zeros((0, 2))


def near_singular(disc, pieces: np.ndarray, points: np.ndarray, radius: float) -> np.ndarray:
    """(m,) bool: the centroid of each of ``pieces`` lies within ``radius`` of one of ``points``."""
    if len(points) == 0 or len(pieces) == 0:
        return np.zeros(len(pieces), bool)
    c = disc.pieces.centroid[pieces]
    order = np.argsort(c[:, 0], kind="stable")
    cx = c[order, 0]
    points = np.asarray(points, float)
    lo = np.searchsorted(cx, points[:, 0] - radius, side="left")
    hi = np.searchsorted(cx, points[:, 0] + radius, side="right")
    near = np.zeros(len(pieces), bool)
    r2 = radius * radius
    for (x, y), a, b in zip(points, lo, hi):    # the singular points, each over its strip
        k = order[a:b]
        near[k] |= (c[k, 0] - x) ** 2 + (c[k, 1] - y) ** 2 < r2
    return near


def largest(disc, pieces: np.ndarray, piece_u: np.ndarray,
            near: np.ndarray | None = None) -> dict[str, tuple]:
    """{"strain": (value, piece, (x, y), body), "rotation": (|value|, ...)} over ``pieces``
    but those ``near`` (bool, a singular point's neighbourhood), and "singular": the largest
    strain over those (piece -1 when there are none); the place and body come along, so that a
    rank whose geometry is only its share can name another rank's piece."""
    none = (0.0, -1, (0.0, 0.0), 0)
    if len(pieces) == 0:
        return {"strain": none, "rotation": none, "singular": none}
    near = np.zeros(len(pieces), bool) if near is None else near
    strain, omega = strain_and_rotation(disc, pieces, piece_u)
    out = {}
    for key, v, sel in (("strain", strain, ~near), ("rotation", np.abs(omega), ~near),
                        ("singular", strain, near)):
        if not sel.any():
            out[key] = none
            continue
        k = np.flatnonzero(sel)[int(np.argmax(v[sel]))]
        p = int(pieces[k])
        out[key] = (float(v[k]), p, tuple(map(float, disc.pieces.centroid[p])),
                    int(disc.pieces.body[p]))
    return out


def _where(found: tuple, body_names: tuple[str, ...]) -> str:
    value, piece, (x, y), b = found
    name = body_names[b] if b < len(body_names) else f"body{b}"
    return f"{value:.3g} at ({x:.4g}, {y:.4g}) in body '{name}'"


def small_strain_warning(disc, body_names: tuple[str, ...], found: dict[str, tuple[float, int]],
                         step: int) -> str | None:
    """The warning for one step's largest strain and rotation over every rank (``found`` as
    from ``largest``), or None when both are within SMALL_STRAIN_LIMIT."""
    parts = [f"largest {key} {_where(found[key], body_names)}" for key in ("strain", "rotation")
             if found[key][0] > SMALL_STRAIN_LIMIT and found[key][1] >= 0]
    if not parts:
        return None
    return (f"static step {step}: " + ", ".join(parts) + f": beyond small-strain validity "
            f"({SMALL_STRAIN_LIMIT:g}); the linear answer does not describe such deformations")


class SmallStrainCheck:
    """The small-strain check of one stage: a log warning at the first step beyond the limit,
    a note once when a singular point's neighbourhood alone is beyond it, and one summary.json
    warning kept current (steps beyond, the first, the largest of each with place and step)."""

    def __init__(self, summary, body_names: tuple[str, ...], stage: str = "static"):
        self.summary, self.body_names, self.stage = summary, body_names, stage
        self.steps = 0                  # steps checked
        self.beyond: list[int] = []     # the steps beyond the limit
        self.worst: dict[str, tuple] = {}       # key: (found, step)
        self.text: str | None = None    # the summary warning as last written
        self.singular_said = False

    def add(self, step: int, found: dict[str, tuple]) -> None:
        """One step's largest values over every rank (``largest``, gathered)."""
        self.steps += 1
        note = small_strain_warning(None, self.body_names, found, step)
        if note is None:
            sing = found.get("singular")
            if sing and sing[0] > SMALL_STRAIN_LIMIT and sing[1] >= 0 and not self.singular_said:
                self.singular_said = True
                logger.info("%s step %d: strain %s, within %g mesh.size of a re-entrant corner "
                            "or crack tip: the elastic singularity there, left out of the "
                            "small-strain check", self.stage, step,
                            _where(sing, self.body_names), SINGULAR_NEAR_H)
            if self.text is not None:       # the count of steps checked moves on
                self._say()
            return
        if not self.beyond:
            logger.warning(note)
        self.beyond.append(step)
        for key in ("strain", "rotation"):
            f = found[key]
            if f[1] >= 0 and f[0] > SMALL_STRAIN_LIMIT and (
                    key not in self.worst or f[0] > self.worst[key][0][0]):
                self.worst[key] = (f, step)
        self._say()

    def _say(self) -> None:
        n = len(self.beyond)
        worst = ", ".join(f"largest {key} {_where(self.worst[key][0], self.body_names)} "
                          f"(step {self.worst[key][1]})"
                          for key in ("strain", "rotation") if key in self.worst)
        text = (f"{self.stage} stage: beyond small-strain validity ({SMALL_STRAIN_LIMIT:g}) in "
                f"{n} of {self.steps} step(s), from step {self.beyond[0]} on: {worst}; the "
                f"linear answer does not describe such deformations (pieces within "
                f"{SINGULAR_NEAR_H:g} mesh.size of a re-entrant corner or a crack tip, where "
                f"the elastic strain is singular, are left out)")
        self.summary.warn_replacing(self.text, text)
        self.text = text

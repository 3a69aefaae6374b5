"""Boundary selectors: which parts of the bodies' boundaries a support or a load acts on.

Pure geometry on the scene's polygons (no PETSc). A selection is an (m, 6) float array with
the columns body index, ring index (0 = outer boundary, k = hole k), x0, y0, x1, y1; each row
is a boundary edge, or the part of one, in the ring's own orientation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the scene module imports this one at run time
    from pmm.scene import Scene, Selector

COLUMNS = ("body", "ring", "x0", "y0", "x1", "y1")
RELATIVE_TOLERANCE = 1e-9


def boundary_segments(scene: Scene) -> np.ndarray:
    """Every boundary edge of every body, (n, 6): body, ring, x0, y0, x1, y1."""
    blocks = []
    for b, body in enumerate(scene.bodies):
        for r, ring in enumerate((body.boundary, *body.holes)):
            start = np.asarray(ring, dtype=float).reshape(-1, 2)
            end = np.roll(start, -1, axis=0)
            ids = np.broadcast_to([float(b), float(r)], (len(start), 2))
            blocks.append(np.hstack([ids, start, end]))
    return np.vstack(blocks) if blocks else np.empty((0, 6))


def bounding_box(segments: np.ndarray) -> tuple[float, float, float, float]:
    """(x_min, y_min, x_max, y_max) of the segments' end points."""
    xs, ys = segments[:, [2, 4]], segments[:, [3, 5]]
    return float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())


def default_tolerance(segments: np.ndarray) -> float:
    """1e-9 times the diagonal of the bounding box: a length well above round-off."""
    if len(segments) == 0:
        return 0.0
    x_min, y_min, x_max, y_max = bounding_box(segments)
    return RELATIVE_TOLERANCE * float(np.hypot(x_max - x_min, y_max - y_min))


def select_segments(scene: Scene, selector: Selector, tol: float | None = None) -> np.ndarray:
    """The parts of body boundary edges that the selector picks, (m, 6) like boundary_segments."""
    segments = boundary_segments(scene)
    if tol is None:
        tol = default_tolerance(segments)
    if selector.side is not None:
        return _on_side(segments, selector.side, tol)
    if selector.segment is not None:
        return _on_segment(segments, selector.segment, tol)
    if selector.body is not None:
        names = [body.name for body in scene.bodies]
        if selector.body not in names:
            raise ValueError(f"unknown body {selector.body!r} (expected one of: {', '.join(names)})")
        return segments[segments[:, 0] == names.index(selector.body)]
    raise ValueError("the selector sets none of side, segment, body")


def _on_side(segments: np.ndarray, side: str, tol: float) -> np.ndarray:
    """Edges with both end points on one side of the bounding box of all bodies."""
    if len(segments) == 0:
        return segments
    x_min, y_min, x_max, y_max = bounding_box(segments)
    columns, value = {
        "left": ([2, 4], x_min), "right": ([2, 4], x_max),
        "bottom": ([3, 5], y_min), "top": ([3, 5], y_max),
    }[side]
    mask = np.all(np.abs(segments[:, columns] - value) <= tol, axis=1)
    return segments[mask]


def _on_segment(segments: np.ndarray, segment: tuple, tol: float) -> np.ndarray:
    """Edges collinear with the segment (both ends within tol of its line), clipped to it."""
    a, b = np.asarray(segment, dtype=float)
    length = float(np.hypot(*(b - a)))
    if length == 0.0 or len(segments) == 0:
        return segments[:0]
    u = (b - a) / length
    n = np.array([-u[1], u[0]])
    p0, p1 = segments[:, 2:4], segments[:, 4:6]
    on_line = (np.abs((p0 - a) @ n) <= tol) & (np.abs((p1 - a) @ n) <= tol)
    t0, t1 = (p0 - a) @ u, (p1 - a) @ u
    lo = np.maximum(np.minimum(t0, t1), 0.0)
    hi = np.minimum(np.maximum(t0, t1), length)
    keep = on_line & (hi - lo > tol)
    # Clip in the edge's own parameter s in [0, 1] so that the rows keep the ring's orientation.
    span = np.where(keep, t1 - t0, 1.0)
    s_lo, s_hi = (lo - t0) / span, (hi - t0) / span
    s_a, s_b = np.minimum(s_lo, s_hi)[:, None], np.maximum(s_lo, s_hi)[:, None]
    q0 = np.where(s_a <= 0.0, p0, p0 + s_a * (p1 - p0))  # unclipped ends stay exact
    q1 = np.where(s_b >= 1.0, p1, p0 + s_b * (p1 - p0))
    return np.hstack([segments[:, :2], q0, q1])[keep]

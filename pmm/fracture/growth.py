"""Growth events: extend a crack at a tip by a straight segment, clipped where it meets a body
boundary or another crack (the crack then runs out there and that end is no longer a tip)."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely

from ..problem import Problem
from .tips import TipState


@dataclass(frozen=True)
class Event:
    crack: int
    start: np.ndarray
    end: np.ndarray
    angle: float              # absolute direction of the new segment, radians from +x
    clipped: bool             # it reached a boundary or another crack
    state: TipState

    def record(self, step: int) -> dict:
        s = self.state
        return {"step": step, "crack": self.crack, "from": self.start.tolist(),
                "to": self.end.tolist(), "angle_deg": wrap_degrees(np.degrees(self.angle)),
                "K_I": s.K_I, "K_II": s.K_II, "sigma_theta_max": float(s.sigma_theta_max),
                "reached": "boundary or crack" if self.clipped else None}


def wrap_degrees(angle: float) -> float:
    """An angle in degrees brought into (-180, 180]."""
    return float(180.0 - (180.0 - angle) % 360.0)


def new_segment(problem: Problem, state: TipState, length: float) -> Event:
    """The segment a growing tip adds, clipped at the first boundary or other crack it meets."""
    tip = state.tip
    angle = tip.direction + state.kink
    start = tip.point
    end = start + length * np.array([np.cos(angle), np.sin(angle)])
    seg = shapely.LineString([start, end])
    obstacles = [problem.bodies[tip.body].boundary]
    for j, c in enumerate(problem.cracks):
        pts = np.asarray(c.points, float)
        if j == tip.crack:    # the crack itself, less its last segment at this tip
            pts = pts[:-1] if tip.end == -1 else pts[1:]
            if len(pts) < 2:
                continue
        obstacles.append(shapely.LineString(pts))
    hits = [h for o in obstacles for h in _points(seg.intersection(o))]
    far = [h for h in hits if np.hypot(*(h - start)) > 1e-9 * length]
    if not far:
        return Event(tip.crack, start, end, float(angle), False, state)
    hit = min(far, key=lambda h: np.hypot(*(h - start)))
    return Event(tip.crack, start, hit, float(angle), True, state)


def _points(geom) -> list[np.ndarray]:
    """Points of an intersection result (a collinear overlap counts by its ends)."""
    if geom.is_empty:
        return []
    return [np.asarray(c) for c in shapely.get_coordinates(geom)]


def apply_events(problem: Problem, events: list[Event]) -> Problem:
    """The problem with each event's segment appended at its tip's end of the crack."""
    cracks = list(problem.cracks)
    for ev in events:
        c = cracks[ev.crack]
        pts = np.asarray(c.points, float)
        pts = np.vstack([pts, ev.end]) if ev.state.tip.end == -1 else np.vstack([ev.end, pts])
        cracks[ev.crack] = replace(c, points=pts)
    return replace(problem, cracks=cracks)

"""Growth events: extend a crack at a tip by a straight segment, clipped where it meets a body
boundary or another crack (the crack then runs out there and that end is no longer a tip).

A segment that would end closer than max(length / 2, h) to a boundary or another crack is
extended to meet it (along its direction if it reaches there, else straight to the nearest
point): a ligament thinner than that cannot be resolved by the mesh, and leaving it would keep
the body from separating. Tips that grow in the same step see each other's new segments: two
that cross (or overlap, head on) are both cut back to where they meet, so the cracks join there
and neither runs on through the other."""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely
import shapely.ops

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
    extended: bool = False    # it was lengthened (or turned) to meet what lies just beyond

    def record(self, step: int) -> dict:
        s = self.state
        return {"step": step, "crack": self.crack, "from": self.start.tolist(),
                "to": self.end.tolist(), "angle_deg": wrap_degrees(np.degrees(self.angle)),
                "K_I": s.K_I, "K_II": s.K_II, "T": s.T, "closed": s.closed,
                "sigma_theta_max": float(s.sigma_theta_max),
                "reached": "boundary or crack" if self.clipped else None,
                "extended": self.extended}


def wrap_degrees(angle: float) -> float:
    """An angle in degrees brought into (-180, 180]."""
    return float(180.0 - (180.0 - angle) % 360.0)


def new_segment(problem: Problem, state: TipState, length: float) -> Event:
    """The segment a growing tip adds: clipped at the first boundary or other crack it meets,
    and run out to one that it would end closer to than max(length / 2, h)."""
    tip = state.tip
    angle = tip.direction + state.kink
    start = tip.point
    d = np.array([np.cos(angle), np.sin(angle)])
    reach = max(0.5 * length, problem.h)
    obstacles = _obstacles(problem, tip, length + reach)
    seg = shapely.LineString([start, start + (length + reach) * d])
    hits = [h for o in obstacles for h in _points(seg.intersection(o))]
    far = [h for h in hits if np.hypot(*(h - start)) > 1e-9 * length]
    if far:
        hit = min(far, key=lambda h: np.hypot(*(h - start)))
        return Event(tip.crack, start, hit, float(angle), True, state,
                     extended=bool(np.hypot(*(hit - start)) > length * (1 + 1e-12)))
    end = start + length * d
    p_end = shapely.Point(end)
    near = min(((o.distance(p_end), o) for o in obstacles), key=lambda t: t[0])
    if near[0] < reach:
        target = np.asarray(shapely.get_coordinates(
            shapely.shortest_line(p_end, near[1]))[1], float)
        target = _first_crossing(start, target, obstacles, length)
        v = target - start
        return Event(tip.crack, start, target, float(np.arctan2(v[1], v[0])), True, state,
                     extended=True)
    return Event(tip.crack, start, end, float(angle), False, state)


def _first_crossing(start: np.ndarray, target: np.ndarray, obstacles: list,
                    length: float) -> np.ndarray:
    """Where the straight run from ``start`` to ``target`` first meets a boundary or a crack:
    a run to the nearest point of the boundary can leave the body on the way (past a corner,
    through a face near the toe) and must end where it does."""
    run = shapely.LineString([start, target])
    hits = [h for o in obstacles for h in _points(run.intersection(o))]
    far = [h for h in hits if np.hypot(*(h - start)) > 1e-9 * length]
    return min(far, key=lambda h: np.hypot(*(h - start))) if far else target


def step_events(problem: Problem, states: list[TipState], length: float) -> list[Event]:
    """The events of one step: each growing tip's new segment (``new_segment``), and those that
    meet one another cut back to where they meet: two that cross, at the crossing; two that run
    along each other (head on, within round-off of one line), at the middle of their overlap
    (the mean of the ends that lie on the other segment)."""
    events = [new_segment(problem, st, length) for st in states]
    ends = [ev.end for ev in events]
    tol = 1e-9 * max(length, problem.h)
    for i in range(len(events)):
        for j in range(i + 1, len(events)):
            meet = _meeting_point(events[i].start, ends[i], events[j].start, ends[j], tol)
            if meet is None:
                continue
            for k in (i, j):
                if np.hypot(*(meet - events[k].start)) > tol:
                    ends[k] = meet
    return [ev if ev.end is end else replace(ev, end=end, clipped=True)
            for ev, end in zip(events, ends)]


def _meeting_point(a0, a1, b0, b1, tol: float) -> np.ndarray | None:
    """Where two new segments meet: their crossing, or the middle of their overlap when they
    run along each other; None when they do not meet, or one only ends on the other (it has
    stopped there already)."""
    a, b = shapely.LineString([a0, a1]), shapely.LineString([b0, b1])
    if a.distance(b) > tol:
        return None
    ends = [p for p, other in ((a0, b), (a1, b), (b0, a), (b1, a))
            if other.distance(shapely.Point(p)) <= tol]
    if len(ends) >= 2:                  # along each other (or touching end to end)
        if _on_one_line(a0, a1, b0, b1, tol):
            return _middle_of_overlap(a0, a1, b0, b1, tol)
        return np.mean(ends, axis=0)
    if len(ends) == 1:                  # a T: one ends on the other, which runs on
        return None
    x = a.intersection(b)               # a crossing inside both
    return np.asarray(shapely.get_coordinates(x)[0], float)


def _on_one_line(a0, a1, b0, b1, tol: float) -> bool:
    """Both ends of b within ``tol`` of the line through a."""
    u = (a1 - a0) / np.hypot(*(a1 - a0))
    return all(abs(u[0] * (q - a0)[1] - u[1] * (q - a0)[0]) <= tol for q in (b0, b1))


def _middle_of_overlap(a0, a1, b0, b1, tol: float) -> np.ndarray:
    """The middle of the overlap of two segments along one line, from the ends' positions along
    a: the mean of the ends found on the other would lose an end that round-off puts just
    beyond ``tol`` (two head-on run-outs, one ending a hair short of the other's start)."""
    length = float(np.hypot(*(a1 - a0)))
    u = (a1 - a0) / length
    tb = sorted((float((b0 - a0) @ u), float((b1 - a0) @ u)))
    lo, hi = max(0.0, tb[0]), min(length, tb[1])
    return a0 + u * (0.5 * (lo + hi)) if hi >= lo - tol else 0.5 * (a1 + b1)


def _obstacles(problem: Problem, tip, behind: float) -> list:
    """The body's boundary and the cracks, less the tip's own crack within ``behind`` of the
    tip along it (at least its last segment): a step shorter than h would otherwise end within
    h of the crack it grows from and run out back onto it."""
    obstacles = [problem.bodies[tip.body].boundary]
    for j, c in enumerate(problem.cracks):
        pts = np.asarray(c.points, float)
        if j == tip.crack:
            ordered = pts if tip.end == 0 else pts[::-1]
            line = shapely.LineString(ordered)
            cut = max(behind, float(np.hypot(*(ordered[1] - ordered[0]))))
            if cut >= line.length:
                continue
            obstacles.append(shapely.ops.substring(line, cut, line.length))
            continue
        obstacles.append(shapely.LineString(pts))
    return obstacles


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

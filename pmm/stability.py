"""Limit-equilibrium factor of safety of a separated mass on the surface that cut it off.

The mass is a polygon; its failure surface is a polyline (the crack path, from its mouth at the
ground surface to where it leaves the body). Each surface segment has its own Mohr-Coulomb
strength (c, tan phi) and the water pressure is given at the polyline's vertices (linear in
between), so the same code serves the model's hydrostatic crack water and Hoek & Bray's uplift.

- A surface whose sliding part is one straight segment: the planar closed form of Hoek & Bray
  (BENCHMARKS 14): FS = [c A + (W cos psi - U - V sin psi) tan phi] / (W sin psi + V cos psi),
  with the water force in the tension crack resolved on the plane.
- Otherwise: the mass as one rigid block (the separated mass of the model is one body; its
  own strength does not enter): the factor F is the largest reduction of the surface's
  strength (c / F, tan phi / F) for which contact forces on the surface can still hold the
  block against its weight and the water, forces and moment (the lower-bound equilibrium of
  rigid-block limit analysis, Livesley 1978). Each surface segment carries a normal force
  N >= 0 (no tension) and a shear |T| <= (c l / 2 + N tan phi) / F at each of its two ends, so
  the resultant may sit anywhere on it: sliding and toppling both count, and a seat the block
  cannot leave without lifting gives no finite F (reported as FS_CAP). A linear program
  (scipy's HiGHS) decides each F; bisection finds the largest. On a plane it is Hoek & Bray's
  value (BENCHMARKS 14: 1.049).
- On request (``method = "spencer"``): Spencer's method (1967) with vertical slices:
  interslice forces parallel at one angle theta, force and moment equilibrium both met; the
  base of a slice is the mass's lowest boundary there. Where no interslice angle meets both
  equilibria, the force equilibrium with horizontal interslice forces (simplified Janbu,
  uncorrected) is given and named so. On a tall mass with steep bases the slice forces are
  nearly indeterminate (the slope's column: F from 0.27 to 9 over the admissible theta,
  force and moment F within 1 % of each other throughout), so the rigid block is the default.

Vertical parts of the surface (a tension crack, steeper than VERTICAL_DEG) carry no contact
force in either method: their water force acts on the mass.

Numpy only; the mass moves towards +x (the slope faces +x).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: surface segments steeper than this (degrees) are tension-crack walls, not slice bases
VERTICAL_DEG = 89.0
#: a path segment within this of the vertical (degrees) is a crack running down, not a tooth
LEAN_DEG = 10.0
#: the largest factor the rigid-block search reports (a block held in its seat at any strength)
FS_CAP = 100.0
#: the separated mass's rigid-block contact points sit this many mesh sizes in from each path
#: segment's ends: the nearest the deformable model's contact stress resultant comes to a path
#: vertex is about the middle of the first face edge. At the ends themselves the LP can balance
#: a column on one corner with a toppling margin of 1e-4 % (the coarse slope: factor 2.62 on
#: one point, while the model topples; 0.55 with the inset)
CONTACT_INSET_H = 0.5


@dataclass(frozen=True)
class Safety:
    factor: float
    method: str                 # "planar (Hoek & Bray)", "Spencer" or the Janbu fallback
    weight: float               # N/m
    water_force: float          # N/m, magnitude of the resultant water force on the surface
    theta_deg: float | None     # Spencer's interslice angle
    #: rigid block: the path segments whose contact forces hold the block at the reported F
    #: (at FS_CAP when it is held at any strength), each {"from", "to" (m), "normal",
    #: "shear" (N/m)}: the equilibrium of least total normal force (one of many)
    seat: tuple[dict, ...] = ()
    #: rigid block: about the exit (the path's last vertex, the foot the block would topple
    #: about) the moment turning the mass out of the slope over the one turning it back
    #: (weight and water, N m/m): below 1 the loads press the block back into its seat
    overturning: float | None = None

    def record(self) -> dict:
        return {"factor": self.factor, "method": self.method, "weight": self.weight,
                "water_force": self.water_force, "theta_deg": self.theta_deg,
                **({"seat": list(self.seat), "overturning": self.overturning}
                   if self.method == "rigid block" else {})}


def polygon_area_centroid(ring: np.ndarray) -> tuple[float, np.ndarray]:
    """Area and centroid of a simple polygon (vertices (n, 2), either orientation)."""
    x, y = ring[:, 0], ring[:, 1]
    xs, ys = np.roll(x, -1), np.roll(y, -1)
    cross = x * ys - xs * y
    a = 0.5 * cross.sum()
    c = np.array([((x + xs) * cross).sum(), ((y + ys) * cross).sum()]) / (6.0 * a)
    return abs(a), c


def split_at_level(surface: np.ndarray, level: float | None, *per_segment: np.ndarray):
    """Insert a vertex where the surface crosses the water level (so that water pressures given
    at the vertices are exact); per-segment arrays are repeated for the split segments."""
    surface = np.asarray(surface, float)
    arrays = [np.broadcast_to(np.asarray(a, float), (len(surface) - 1,)) for a in per_segment]
    if level is None:
        return (surface, *arrays)
    y0, y1 = surface[:-1, 1], surface[1:, 1]
    cut = np.flatnonzero((y0 - level) * (y1 - level) < 0)
    t = (level - y0[cut]) / (y1[cut] - y0[cut])
    pts = surface[cut] + t[:, None] * (surface[cut + 1] - surface[cut])
    return (np.insert(surface, cut + 1, pts, axis=0),
            *[np.insert(a, cut, a[cut]) for a in arrays])


def hydrostatic(surface: np.ndarray, level: float | None, unit_weight: float) -> np.ndarray:
    """Water pressure at the surface's vertices from a free surface at ``level`` (the model's
    crack water: every face below the level takes gamma_w (level - y)); split the surface at
    the level first (``split_at_level``)."""
    if level is None:
        return np.zeros(len(surface))
    return unit_weight * np.maximum(level - surface[:, 1], 0.0)


def crack_then_drain(surface: np.ndarray, crack_end: int, level: float,
                     unit_weight: float) -> np.ndarray:
    """Hoek & Bray's water: hydrostatic down the tension crack (vertices 0..crack_end), then
    falling linearly along the sliding surface to zero where it daylights."""
    p = hydrostatic(surface, level, unit_weight)
    seg = np.linalg.norm(np.diff(surface[crack_end:], axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    p[crack_end:] = p[crack_end] * (1.0 - s / s[-1])
    return p


def _segment_water(surface: np.ndarray, pressure: np.ndarray):
    """Per segment: water force vector on the mass and its point of application."""
    a, b = surface[:-1], surface[1:]
    d = b - a
    length = np.linalg.norm(d, axis=1)
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1) / length[:, None]     # left of a->b
    pa, pb = pressure[:-1], pressure[1:]
    force = 0.5 * (pa + pb) * length
    frac = np.where(pa + pb > 0, (pa + 2 * pb) / (3 * np.where(pa + pb > 0, pa + pb, 1)), 0.5)
    at = a + frac[:, None] * d
    return normal, force, at, length


def _into_mass(surface: np.ndarray, normal: np.ndarray, mass: np.ndarray) -> np.ndarray:
    """Flip each segment normal to point into the mass (tested just beside the midpoint)."""
    mid = 0.5 * (surface[:-1] + surface[1:])
    probe = mid + 1e-6 * max(np.ptp(mass[:, 0]), np.ptp(mass[:, 1])) * normal
    inside = _contains(mass, probe)
    return np.where(inside[:, None], normal, -normal)


def _contains(ring: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """Even-odd point-in-polygon test, vectorized over points."""
    x, y = ring[:, 0][None], ring[:, 1][None]
    xs, ys = np.roll(ring[:, 0], -1)[None], np.roll(ring[:, 1], -1)[None]
    px, py = pts[:, 0][:, None], pts[:, 1][:, None]
    crosses = (y > py) != (ys > py)
    xint = x + (py - y) * (xs - x) / np.where(ys != y, ys - y, 1.0)
    return np.sum(crosses & (px < xint), axis=1) % 2 == 1


def turns_back(surface: np.ndarray) -> bool:
    """Whether the path steps back against the direction it runs out in by more than
    LEAN_DEG from the vertical: a zigzag whose teeth lock the mass into the ground (a crack
    that leans back by a few degrees as it runs down is not one)."""
    d = np.diff(np.asarray(surface, float), axis=0)
    length = np.linalg.norm(d, axis=1)
    steep = np.degrees(np.arctan2(np.abs(d[:, 1]), np.abs(d[:, 0]))) > 90.0 - LEAN_DEG
    way = np.sign(surface[-1, 0] - surface[0, 0]) or 1.0
    return bool(np.any(~steep & (way * d[:, 0] < -1e-3 * length)))


def factor_of_safety(mass: np.ndarray, surface: np.ndarray, cohesion: np.ndarray,
                     tan_phi: np.ndarray, pressure: np.ndarray, unit_weight: float,
                     slices: int = 60, method: str = "auto", inset: float = 0.0) -> Safety:
    """Factor of safety of the ``mass`` polygon sliding on ``surface`` (a polyline along part of
    its boundary, from the ground surface down to the exit); ``cohesion`` and ``tan_phi`` per
    segment, water ``pressure`` per vertex (Pa). ``method``: "auto" (planar when the sliding
    part is one plane of one strength, else the rigid block), "rigid" or "spencer". ``inset``
    (m): the rigid block's contact points sit this far in from each segment's ends (at most a
    quarter of the segment), so that its contact forces cannot balance the block on a single
    path vertex (a knife edge no deformable ground holds). Path segments shorter than
    ``inset`` are merged into their neighbours first (``without_short_segments``)."""
    mass, surface = np.asarray(mass, float), np.asarray(surface, float)
    cohesion = np.broadcast_to(np.asarray(cohesion, float), (len(surface) - 1,))
    tan_phi = np.broadcast_to(np.asarray(tan_phi, float), (len(surface) - 1,))
    surface, cohesion, tan_phi, pressure = without_short_segments(
        surface, cohesion, tan_phi, np.asarray(pressure, float), inset)
    area, centroid = polygon_area_centroid(mass)
    W = unit_weight * area
    normal, force, at, length = _segment_water(surface, np.asarray(pressure, float))
    normal = _into_mass(surface, normal, mass)
    water = normal * force[:, None]                     # (nseg, 2) on the mass
    steep = np.degrees(np.arctan2(np.abs(np.diff(surface[:, 1])),
                                  np.abs(np.diff(surface[:, 0])))) > VERTICAL_DEG
    slide = ~steep
    water_total = float(np.linalg.norm(water.sum(axis=0)))
    dirs = np.diff(surface, axis=0)[slide]
    dirs = dirs / np.linalg.norm(dirs, axis=1)[:, None]
    planar = slide.sum() > 0 and np.allclose(np.abs(dirs @ dirs[0]), 1.0, atol=1e-9)
    if method == "auto" and planar and np.allclose(cohesion[slide], cohesion[slide][0]) \
            and np.allclose(tan_phi[slide], tan_phi[slide][0]):
        return _planar(W, water, slide, normal, length, cohesion, tan_phi, dirs[0], water_total)
    if method in ("auto", "rigid"):
        return _rigid_block(surface, W, centroid, water, at, slide, normal, length, cohesion,
                            tan_phi, water_total, inset)
    return _spencer(mass, surface, W, centroid, water, at, steep, cohesion, tan_phi,
                    np.asarray(pressure, float), unit_weight, slices, water_total)


def without_short_segments(surface: np.ndarray, cohesion: np.ndarray, tan_phi: np.ndarray,
                           pressure: np.ndarray, shortest: float):
    """The path with every segment shorter than ``shortest`` merged into a neighbour: the
    vertex between them goes (at the path's ends, the inner one, so the path still starts and
    ends where it did), and the merged segment keeps the longer one's strength. A facet of a
    few centimetres where a growth step met the face is below the mesh's resolution, yet a
    near-flat one would be a seat that carries any force in the rigid block (a block on a 35
    degree plane with a 3 cm step at its toe read 1.73 against Hoek & Bray's 0.88)."""
    pts, c, t, p = surface, np.array(cohesion), np.array(tan_phi), pressure
    while len(pts) > 2 and shortest > 0:
        L = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        k = int(np.argmin(L))
        if L[k] >= shortest:
            break
        # drop vertex v, joining segments v - 1 and v
        v = k if k == len(L) - 1 else k + 1
        keep = v - 1 if L[v - 1] >= L[v] else v        # the segment whose strength stays
        c[v - 1], t[v - 1] = c[keep], t[keep]
        pts, p = np.delete(pts, v, axis=0), np.delete(p, v)
        c, t = np.delete(c, v), np.delete(t, v)
    return pts, c, t, p


def _planar(W, water, slide, normal, length, cohesion, tan_phi, direction, water_total) -> Safety:
    """Hoek & Bray's plane: resolve weight and water on the plane; the tension crack's water
    drives, the plane's water lifts."""
    t = direction if direction[1] < 0 else -direction          # down the plane
    n = normal[slide][0]                                       # into the mass (up)
    crack = water[~slide].sum(axis=0)
    U = float(np.sum(water[slide] @ n))                        # uplift on the plane (>= 0)
    gravity = np.array([0.0, -W])
    drive = float((gravity + crack) @ t)
    normal_force = float(-(gravity + crack) @ n) - U
    A = float(length[slide].sum())
    resist = cohesion[slide][0] * A + normal_force * tan_phi[slide][0]
    factor = resist / drive if drive > 0 else float("inf")
    return Safety(float(factor), "planar (Hoek & Bray)", float(W), water_total, None)


def _rigid_block(surface, W, centroid, water, at, slide, normal, length, cohesion, tan_phi,
                 water_total, inset: float = 0.0) -> Safety:
    """The rigid block's factor (see the module docstring): bisection on F over [1/FS_CAP,
    FS_CAP] of the feasibility of the contact forces' linear program."""
    from scipy.optimize import linprog

    seg = np.flatnonzero(slide)
    # two points on each segment, ``inset`` in from its ends (at most a quarter of it)
    along = np.diff(surface, axis=0)[seg] / length[seg][:, None]
    d = np.minimum(inset, 0.25 * length[seg])[:, None]
    pts = np.concatenate([surface[seg] + d * along, surface[seg + 1] - d * along])
    n = np.concatenate([normal[seg], normal[seg]])                   # into the mass
    t = np.stack([-n[:, 1], n[:, 0]], axis=1)
    c = np.concatenate([0.5 * cohesion[seg] * length[seg]] * 2)
    tp = np.concatenate([tan_phi[seg]] * 2)
    m = len(pts)

    def cross(p, v):
        return p[:, 0] * v[:, 1] - p[:, 1] * v[:, 0]

    load = water.sum(axis=0) + np.array([0.0, -W])
    moment = float(np.sum(cross(at, water)) - centroid[0] * W)
    A_eq = np.vstack([np.concatenate([n[:, 0], t[:, 0]]), np.concatenate([n[:, 1], t[:, 1]]),
                      np.concatenate([cross(pts, n), cross(pts, t)])])
    b_eq = -np.array([load[0], load[1], moment])
    size = max(np.ptp(surface[:, 0]), np.ptp(surface[:, 1]), 1.0)
    ref = W if W > 0 else max(float(np.abs(load).max()), 1.0)       # no weight: the water's
    scale = np.array([ref, ref, ref * size])[:, None]                # forces and moments ~ 1
    eye = np.eye(m)
    bounds = [(0, None)] * m + [(None, None)] * m

    def solve(F: float, least: bool = False):
        # |T| <= (c + N tan phi) / F as two rows: T - N tan phi / F <= c / F and -T - ... <= c / F
        A_ub = np.vstack([np.hstack([-np.diag(tp) / F, eye]), np.hstack([-np.diag(tp) / F, -eye])])
        b_ub = np.concatenate([c, c]) / F
        cost = np.concatenate([np.ones(m), np.zeros(m)]) if least else np.zeros(2 * m)
        # the unknowns in units of ref too (x = ref y): HiGHS drops matrix entries below 1e-9,
        # and A / ref alone was 1e-12 for a 12 km slope (its factor came out 0)
        r = linprog(cost, A_ub=A_ub, b_ub=b_ub / ref, A_eq=A_eq * (ref / scale),
                    b_eq=b_eq / scale[:, 0], bounds=bounds, method="highs")
        if r.status == 0:
            r.x = r.x * ref
        return r

    def holds(F: float) -> bool:
        return solve(F).status == 0

    lo, hi = 1.0 / FS_CAP, FS_CAP
    if m == 0 or not holds(lo):
        factor = 0.0
    elif holds(hi):
        factor = FS_CAP
    else:
        for _ in range(50):
            mid = np.sqrt(lo * hi)
            lo, hi = (mid, hi) if holds(mid) else (lo, mid)
        factor = float(np.sqrt(lo * hi))
    seat: tuple[dict, ...] = ()
    if factor > 0:
        r = solve(FS_CAP if factor >= FS_CAP else lo, least=True)
        if r.status == 0:
            k = len(seg)
            N, T = r.x[:k] + r.x[k:m], r.x[m:m + k] + r.x[m + k:]
            seat = tuple({"from": surface[i].tolist(), "to": surface[i + 1].tolist(),
                          "normal": float(N[j]), "shear": float(T[j])}
                         for j, i in enumerate(seg) if N[j] > 1e-3 * ref or abs(T[j]) > 1e-3 * ref)
    return Safety(factor, "rigid block", float(W), water_total, None, seat,
                  _overturning(surface[-1], W, centroid, water, at))


def _overturning(foot: np.ndarray, W: float, centroid: np.ndarray, water: np.ndarray,
                 at: np.ndarray) -> float | None:
    """About ``foot`` the clockwise moment (turning a mass that moves towards +x out of the
    slope) of the weight and the water forces over their counter-clockwise one."""
    r = np.vstack([at, centroid[None]]) - foot
    f = np.vstack([water, [[0.0, -W]]])
    moment = r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]
    back = float(moment[moment > 0].sum())
    return float(np.sum(-moment[moment < 0]) / back) if back > 0 else None


def _lower_boundary(ring: np.ndarray, x: np.ndarray) -> np.ndarray:
    """The lowest point of the polygon on each vertical line x (nan where it misses)."""
    a, b = ring, np.roll(ring, -1, axis=0)
    xa, xb = a[:, 0][None], b[:, 0][None]
    lo, hi = np.minimum(xa, xb), np.maximum(xa, xb)
    xx = x[:, None]
    hit = (xx >= lo) & (xx <= hi) & (hi > lo)
    t = (xx - xa) / np.where(xb != xa, xb - xa, 1.0)
    y = a[:, 1][None] + t * (b[:, 1] - a[:, 1])[None]
    return np.where(hit, y, np.inf).min(axis=1)


def _left_of(ring: np.ndarray, xc: float) -> tuple[float, np.ndarray]:
    """Area and first moment (about the origin) of the part of the polygon with x <= xc
    (Sutherland-Hodgman against one half-plane, then the shoelace formula)."""
    a, b = ring, np.roll(ring, -1, axis=0)
    ina, inb = a[:, 0] <= xc, b[:, 0] <= xc
    t = (xc - a[:, 0]) / np.where(b[:, 0] != a[:, 0], b[:, 0] - a[:, 0], 1.0)
    cut = a + t[:, None] * (b - a)
    cand = np.stack([a, cut], axis=1)                      # per edge: its start, its crossing
    keep = np.stack([ina, ina != inb], axis=1)
    poly = cand[keep]
    if len(poly) < 3:
        return 0.0, np.zeros(2)
    x, y = poly[:, 0], poly[:, 1]
    xs, ys = np.roll(x, -1), np.roll(y, -1)
    cr = x * ys - xs * y
    area = 0.5 * cr.sum()
    moment = np.array([((x + xs) * cr).sum(), ((y + ys) * cr).sum()]) / 6.0
    sign = 1.0 if area >= 0 else -1.0
    return sign * area, sign * moment


def _nearest_segment_pairs(seg: np.ndarray, pts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the segment (k, 2, 2) nearest each point, and the parameter along it."""
    a, d = seg[:, 0][None], (seg[:, 1] - seg[:, 0])[None]
    t = np.clip(np.einsum("mkc,mkc->mk", pts[:, None] - a, d) / np.einsum("mkc,mkc->mk", d, d),
                0, 1)
    dist = np.linalg.norm(pts[:, None] - (a + t[..., None] * d), axis=2)
    k = dist.argmin(axis=1)
    return k, t[np.arange(len(pts)), k]


def _spencer(mass, surface, W_total, centroid, water, at, steep, cohesion, tan_phi, pressure,
             unit_weight, n_slices, water_total) -> Safety:
    """Spencer's method on vertical slices between the mass's leftmost and rightmost points."""
    x0, x1 = mass[:, 0].min(), mass[:, 0].max()
    # slice edges at every vertex of the mass as well, so that each base is straight
    xe = np.unique(np.concatenate([np.linspace(x0, x1, n_slices + 1), mass[:, 0]]))
    xe = xe[np.concatenate([[True], np.diff(xe) > 1e-9 * (x1 - x0)])]
    n_slices = len(xe) - 1
    eps = 1e-9 * (x1 - x0)
    ye = _lower_boundary(mass, np.clip(xe, x0 + eps, x1 - eps))
    xm = 0.5 * (xe[:-1] + xe[1:])
    # slice weights and their centroids: the polygon's area in each strip, exactly
    left = [_left_of(mass, x) for x in xe]
    area_left = np.array([a for a, _ in left])
    moment_left = np.array([m for _, m in left])
    A = np.diff(area_left)
    W = unit_weight * A
    rW = np.diff(moment_left, axis=0) / np.where(A > 0, A, 1.0)[:, None]
    base = np.stack([xe, ye], axis=1)
    db = np.diff(base, axis=0)
    l = np.linalg.norm(db, axis=1)
    alpha = np.arctan2(-db[:, 1], db[:, 0])    # > 0: the base dips towards +x
    mid = 0.5 * (base[:-1] + base[1:])
    # surface segments on the mass's lowest boundary are slice bases; the others (tension-crack
    # walls, the roofs of notches in a zigzag path) pass their water force to the slice below
    seg_mid = 0.5 * (surface[:-1] + surface[1:])
    tol = 1e-6 * (x1 - x0) + 1e-9
    low = _lower_boundary(mass, np.clip(seg_mid[:, 0], x0 + eps, x1 - eps))
    is_base = ~steep & (np.abs(seg_mid[:, 1] - low) < 1e-4 * np.linalg.norm(np.diff(surface, axis=0), axis=1) + tol)
    base_ids = np.flatnonzero(is_base)
    c = np.zeros(n_slices)
    tp = np.zeros(n_slices)
    u = np.zeros(n_slices)
    if len(base_ids):
        sub = np.stack([surface[base_ids], surface[base_ids + 1]], axis=1)
        kk, t = _nearest_segment_pairs(sub, mid)
        k = base_ids[kk]
        foot = surface[k] + t[:, None] * (surface[k + 1] - surface[k])
        on_surface = np.linalg.norm(mid - foot, axis=1) < 1e-3 * l.max() + tol
        c = np.where(on_surface, cohesion[k], 0.0)
        tp = np.where(on_surface, tan_phi[k], 0.0)
        u = np.where(on_surface, pressure[k] + t * (pressure[k + 1] - pressure[k]), 0.0)
    U = u * l
    Fext = np.zeros((n_slices, 2))
    Mext = np.zeros(n_slices)                 # their moment about the slice's base midpoint
    other = np.flatnonzero(~is_base)
    if len(other):
        sl = np.clip(np.searchsorted(xe, at[other, 0]) - 1, 0, n_slices - 1)
        np.add.at(Fext, sl, water[other])
        arm = at[other] - mid[sl]
        np.add.at(Mext, sl, arm[:, 0] * water[other, 1] - arm[:, 1] * water[other, 0])
    sa, ca = np.sin(alpha), np.cos(alpha)
    Wn = W * ca - Fext[:, 0] * sa - Fext[:, 1] * ca
    Wd = W * sa + Fext[:, 0] * ca - Fext[:, 1] * sa

    def Q(F, theta):
        num = Wd - (c * l + (Wn - U) * tp) / F
        den = np.cos(alpha + theta) + np.sin(alpha + theta) * tp / F
        return num / den

    def cross(r, f):
        return r[:, 0] * f[:, 1] - r[:, 1] * f[:, 0]

    def force_residual(F, theta):
        return Q(F, theta).sum()

    def moment_residual(F, theta):
        e = np.array([np.cos(theta), np.sin(theta)])
        q = Q(F, theta)[:, None] * e[None]
        g = np.stack([np.zeros_like(W), -W], axis=1)
        return float(np.sum(cross(rW - mid, g) + Mext + cross(mid, q)))

    def solve_F(residual, theta):
        """F in the range where every slice's denominator stays positive (m_alpha > 0)."""
        cos, sin = np.cos(alpha + theta), np.sin(alpha + theta)
        if np.any(cos <= 0):
            return np.nan
        lo, hi = max(1e-3, 1.001 * float(np.max(-sin * tp / cos))), 1e3
        if lo >= hi:
            return np.nan
        rlo, rhi = residual(lo, theta), residual(hi, theta)
        if np.sign(rlo) == np.sign(rhi):
            return np.nan
        for _ in range(100):
            m = np.sqrt(lo * hi)
            rm = residual(m, theta)
            if np.sign(rm) == np.sign(rlo):
                lo, rlo = m, rm
            else:
                hi = m
        return np.sqrt(lo * hi)

    thetas = np.radians(np.linspace(-85.3, 84.7, 171))   # off whole degrees: theta = -alpha
    gap = np.array([solve_F(force_residual, th) - solve_F(moment_residual, th) for th in thetas])
    ok = np.isfinite(gap)
    sign_change = np.flatnonzero(ok[:-1] & ok[1:] & (np.sign(gap[:-1]) != np.sign(gap[1:])))
    if len(sign_change) == 0:
        # interslice forces parallel to a base (a plane with nothing turning the mass): the
        # moments balance for any F there, so the force equilibrium alone decides
        for th in np.unique(-alpha):
            F = solve_F(force_residual, th)
            if np.isfinite(F) and abs(moment_residual(F, th)) <= 0.05 * W_total * np.diff(xe).max():
                return Safety(float(F), "Spencer", float(W_total), water_total,
                              float(np.degrees(th)))
        # no interslice angle meets both: force equilibrium with horizontal interslice forces
        F = solve_F(force_residual, 0.0)
        if not np.isfinite(F):
            raise ValueError("neither Spencer's method nor simplified Janbu has a solution")
        return Safety(float(F), "simplified Janbu (Spencer found no interslice angle)",
                      float(W_total), water_total, 0.0)
    i = sign_change[np.argmin(np.abs(thetas[sign_change]))]
    a, b = thetas[i], thetas[i + 1]
    ga = gap[i]
    for _ in range(60):
        m = 0.5 * (a + b)
        gm = solve_F(force_residual, m) - solve_F(moment_residual, m)
        if np.sign(gm) == np.sign(ga):
            a, ga = m, gm
        else:
            b = m
    theta = 0.5 * (a + b)
    return Safety(float(solve_F(force_residual, theta)), "Spencer", float(W_total), water_total,
                  float(np.degrees(theta)))

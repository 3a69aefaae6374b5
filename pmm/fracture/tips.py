"""Crack tips: where they are, and whether and where they grow (maximum tangential stress).

Two ways to evaluate a tip (SCENE.md [fracture] method); both start from the interaction
integral's K_I, K_II and T (with the body force and every face traction, contact included):

- ``sampled_stress`` (Lin & Ku): the tangential stress sigma_tt of the whole field at distance r0
  over the directions ahead of the tip: the singular K_I, K_II field plus the regular stress
  fitted on the triangles around the tip (``regular_stress_fit``); the largest value gives the
  kink, growth when it reaches the strength (tensile_strength, or K_IC / sqrt(2 pi r0)).
- ``interaction_integral``: growth when the MTS K_eq from K_I and K_II reaches K_IC
  (K_IC = fracture_toughness, or tensile_strength * sqrt(2 pi r0)); sigma_theta_max is
  reported as K_eq / sqrt(2 pi r0). The kink of an open tip's step of growth_length is the
  one that leaves the new tip in mode I with the T-stress over the step (local symmetry,
  ``criterion.local_symmetry_kink``): the MTS kink of K alone overshoots wherever T sqrt(l)
  is large against K, as in the ground, and the path then zigzags. A negative K_I (faces
  pressed together) enters the criterion as 0: the kink is then the shear one of the MTS
  criterion (up to 70.5 degrees), never a crack turned backwards.

A closed tip (the faces touch next to it, ``tip_is_closed``) has K_I = 0 in both criteria and in
what is reported: contact keeps the faces from opening, so there is no opening mode. The
integral's K_I there is no measurement of one: it is the difference of a domain term and the
springs' face term, each about the contact stress times sqrt(ring), which nearly cancel (on
the closed, kinked tips of the path examples/slope_slanted.toml took with the integral's K_I,
events 2-4: -96 and +114, -127 and +301, -167 and -419 kPa m^0.5, leaving +17.5, +173, -587),
and its sign follows the fit of the springs' tractions (a flat mean had given -45 where the
line fit gives +17.5); on the straight friction
crack of BENCHMARKS 12 it is -1.5 % of K_II at h = a/10 and -2.6 % at a/20, the penalty's
interpenetration and the fit. K_II stays the integral's with the tractions (friction crack:
within 0.2 % at a/20). The integral's own value is kept as ``K_I_integral``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import shapely

from ..discretize import Discretization
from ..fields import piece_stress
from ..problem import Problem
from .criterion import equivalent_sif, kink_angle, local_symmetry_kink
from .sif import (TRI_POINTS, TRI_WEIGHTS, CrackBranch, TipIntegrals, interaction_integrals,
                  tip_frame, williams_fields)

#: directions sampled around a tip by sampled_stress: ahead of the crack (the regular stress is
#: fitted ahead of it, and MTS kinks of a tensile crack stay within +-70.5 deg anyway)
SAMPLE_DEG = np.linspace(-90.0, 90.0, 181)
#: the regular stress is fitted on whole triangles from this distance to the tip (in h) ...
FIT_INNER_H = 3.0
#: ... out to this far beyond max(r0, FIT_INNER_H h) (in h) ...
FIT_REACH_H = 7.0
#: ... and within this angle of the crack's direction (degrees): behind, across the faces, the
#: regular stress jumps
FIT_DEG = 120.0
#: the Williams terms (n: stress ~ r^(n/2 - 1)) of the fit, both modes each: n = 3, the
#: r^(1/2) term, is the first regular one a polynomial cannot give; n = -1, r^(-3/2), stands for
#: the discretization's error near the tip (a tip shifted along the crack: the crack opens as
#: one about 0.8 h shorter) and is left out of the stress at r0
FIT_WILLIAMS = (3,)
FIT_ERROR_TERM = -1
#: fewer whole triangles than this in the fit region: the regular stress is its constant only
MIN_FIT_TRIANGLES = 16
#: interaction-integral radius in mesh sizes, where nothing nearer limits it (``ring_limits``)
SIF_RADIUS_H = 4.0
#: the ring keeps this fraction of the distance to the far end of its own crack (or to where
#: the crack turns back towards the tip): the auxiliary fields' cut follows the crack out of
#: the ring, and the other tip's singular field stays out of it
SIF_OWN_CRACK = 0.8
#: below this radius (in h) the integral loses accuracy (Griffith and 45-degree cracks, h = a/10
#: to a/2.5: within 1-2 % of the 4 h value from 2.5 h up, 3-11 % low at 1.5-2 h): a warning
SIF_MIN_RADIUS_H = 2.5
#: the ring is never smaller than this (in h): it holds the tip's triangle and its neighbours
#: (whose vertices lie within sqrt(3) h of the tip); a ring inside one element measures the
#: discretization, not the crack (K_I 7 times too low was seen at 0.063 h)
SIF_FLOOR_H = 2.0
#: contact points standing for less than this length (in h) do not say whether a tip is closed
#: (at 1e-6 a point of 1.17e-6 h at the tip itself, open, read the mirrored slope of
#: tests/test_outside5_mirror.py open: K_I 3818 against 0 facing the other way)
MIN_POINT_WEIGHT = 1e-4


@dataclass(frozen=True)
class Tip:
    crack: int
    end: int                  # 0: the crack's first point, -1: its last
    point: np.ndarray         # (2,)
    direction: float          # radians, the crack's direction at the tip (pointing ahead)
    body: int


@dataclass(frozen=True)
class TipState:
    tip: Tip
    K_I: float | None
    K_II: float | None
    sigma_theta_max: float
    kink: float               # radians, relative to the tip direction, counter-clockwise
    strength: float           # what sigma_theta_max is compared with
    grows: bool
    T: float = 0.0            # T-stress, Pa
    r0: float = 0.0           # where sigma_theta is taken, m
    closed: bool = False      # the faces touch next to the tip (converged contact state)
    kink_at_edge: bool = False  # the largest sigma_theta is at the edge of the search range
    radius: float = 0.0       # outer radius of the interaction integral's ring, m
    K_I_integral: float | None = None  # the interaction integral's K_I (K_I is 0 when closed)

    def record(self) -> dict:
        """The summary.json entry."""
        return {"crack": self.tip.crack, "point": self.tip.point.tolist(),
                "direction_deg": float(np.degrees(self.tip.direction)),  # atan2: (-180, 180]
                "K_I": self.K_I, "K_II": self.K_II, "T": self.T, "r0": self.r0,
                "closed": self.closed, "K_I_integral": self.K_I_integral,
                "sif_radius": self.radius,
                "sigma_theta_max": float(self.sigma_theta_max),
                "kink_deg": float(np.degrees(self.kink)), "strength": float(self.strength),
                "grows": bool(self.grows)}


def crack_length(points: np.ndarray) -> float:
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def find_tips(problem: Problem) -> list[Tip]:
    """Ends of growing cracks that lie strictly inside a body (not on a boundary or a crack)."""
    tol = 1e-6 * problem.h
    tips = []
    for k, c in enumerate(problem.cracks):
        if not c.grow:
            continue
        pts = np.asarray(c.points, float)
        for end, prev in ((0, 1), (-1, -2)):
            p = pts[end]
            body = next((b for b, poly in enumerate(problem.bodies)
                         if poly.contains(shapely.Point(p))
                         and poly.boundary.distance(shapely.Point(p)) > tol), None)
            if body is None or _on_other_crack(problem, k, p, tol):
                continue
            d = p - pts[prev]
            tips.append(Tip(k, end, p, float(np.arctan2(d[1], d[0])), body))
    return tips


def _on_other_crack(problem: Problem, k: int, p: np.ndarray, tol: float) -> bool:
    pt = shapely.Point(p)
    return any(shapely.linestrings(c.points).distance(pt) <= tol
               for j, c in enumerate(problem.cracks) if j != k)


def pieces_at(disc: Discretization, xy: np.ndarray) -> np.ndarray:
    """The piece holding each point (m, 2); -1 where no material is."""
    tri = disc.grid.locate(xy)
    order_tri = disc.pieces.tri
    lo = np.searchsorted(order_tri, tri, side="left")
    hi = np.searchsorted(order_tri, tri, side="right")
    out = np.full(len(xy), -1, dtype=np.int64)
    for offset in range(int((hi - lo).max(initial=0))):
        cand = lo + offset
        ok = (cand < hi) & (out < 0) & (tri >= 0)
        if not ok.any():
            break
        c = cand[ok]
        inside = ~disc.pieces.cut[c]
        cut = np.flatnonzero(disc.pieces.cut[c])
        if len(cut):
            inside[cut] = shapely.contains_xy(disc.pieces.geoms[c[cut]], xy[ok][cut, 0],
                                              xy[ok][cut, 1])
        idx = np.flatnonzero(ok)[inside]
        out[idx] = c[inside]
    return out


def tangential_stress(sigma: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """sigma_tt (m,) of stresses (m, 3) on the radial line at absolute angle ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    return sigma[:, 0] * s * s + sigma[:, 1] * c * c - 2.0 * sigma[:, 2] * s * c



def tip_r0(problem: Problem, tip: Tip, r0: float | None, initial_length: list[float]) -> float:
    """r0 of the scene, or 0.1 x half the crack's initial length."""
    return float(r0) if r0 is not None else 0.05 * initial_length[tip.crack]


def ring_limits(problem: Problem, tip: Tip) -> dict[str, float]:
    """What bounds the interaction integral's ring at a tip (m): ``mesh`` SIF_RADIUS_H h;
    ``crack`` SIF_OWN_CRACK of the distance to the far end of the tip's own crack, or to where
    it first turns back towards the tip (its kinks inside the ring are taken exactly: the
    auxiliary fields' cut follows the crack, and its faces carry the extra terms, sif.py);
    ``boundary`` the distance to the body's boundary and ``other crack`` to the nearest other
    crack: the domain form has no terms for them inside the ring."""
    pts = np.asarray(problem.cracks[tip.crack].points, float)
    ordered = pts if tip.end == 0 else pts[::-1]
    branch = CrackBranch((ordered - tip.point) @ tip_frame(tip.direction).T)
    turn = len(branch.r) - 1                       # the last vertex the cut follows by radius
    rest = ordered[turn:]
    pt = shapely.Point(tip.point)
    far = (float(branch.reach) if len(rest) < 2
           else min(float(branch.reach), shapely.LineString(rest).distance(pt)))
    others = [shapely.LineString(np.asarray(c.points, float)).distance(pt)
              for j, c in enumerate(problem.cracks) if j != tip.crack]
    return {"mesh": SIF_RADIUS_H * problem.h, "crack": SIF_OWN_CRACK * far,
            "boundary": float(problem.bodies[tip.body].boundary.distance(pt)),
            "other crack": float(min(others, default=np.inf))}


def sif_radius(problem: Problem, tip: Tip) -> float:
    """Outer radius of the interaction integral's weight: the smallest of ``ring_limits``, and
    never below SIF_FLOOR_H h (the tip's triangle and its neighbours)."""
    return max(min(ring_limits(problem, tip).values()), SIF_FLOOR_H * problem.h)


def short_ring_message(problem: Problem, tip: Tip, radius: float) -> str | None:
    """Why a tip's ring is below SIF_MIN_RADIUS_H h and what avoids it; None when it is not."""
    h = problem.h
    if radius >= SIF_MIN_RADIUS_H * h:
        return None
    limits = ring_limits(problem, tip)
    name, value = min(((k, v) for k, v in limits.items() if k != "mesh"), key=lambda kv: kv[1])
    size = value / SIF_MIN_RADIUS_H
    if name == "crack":
        cause = (f"the crack is short for the mesh: a mesh.size of at most {size:.3g} m "
                 f"avoids it")
    else:
        what = "the body's boundary" if name == "boundary" else "another crack"
        held = ", which the ring holds" if value < radius else ""
        cause = (f"the tip is {value:.3g} m from {what}{held}: a mesh.size of at most "
                 f"{size:.3g} m avoids it")
    return (f"K from a ring of radius {radius:.3g} m, below {SIF_MIN_RADIUS_H:g} mesh.size (the "
            f"ring stays within {SIF_OWN_CRACK:g} of the crack's reach, off the boundary and "
            f"other cracks, and at least {SIF_FLOOR_H:g} mesh.size): K is less accurate there; "
            f"{cause}")


@dataclass(frozen=True)
class RegularStress:
    """The fitted regular stress near a tip: sigma_reg(xl) = regular_basis(xl, scale) @ coefficients
    in global components (xx, yy, xy), xl in tip coordinates; the error term's coefficients are
    zero (``regular_stress_fit``)."""
    frame: np.ndarray          # (2, 2) tip_frame
    scale: float               # length the basis is written in (the fit's outer radius), m
    coefficients: np.ndarray   # (nbasis,)

    def at(self, xl: np.ndarray) -> np.ndarray:
        """Global stress (m, 3) at tip coordinates xl (m, 2)."""
        return regular_basis(xl, self.frame, self.scale) @ self.coefficients


def regular_stress_fit(problem: Problem, disc: Discretization, piece_u: np.ndarray, tip: Tip,
                       ii: TipIntegrals, reach: float) -> RegularStress:
    """The regular stress near a tip, fitted on the computed stress with the K field taken out.

    Per whole triangle between FIT_INNER_H h and ``reach`` from the tip, ahead of the crack
    (within FIT_DEG of its direction): its constant stress minus the mean of the singular
    K_I, K_II field over it. The constant terms are the interaction integral's (T along the
    crack, the faces' normal and shear stress across it: the regular stress at the tip); the
    rest enters a least-squares fit weighted by area with ``regular_basis``: x1, x2 per component
    (gravity, linear face loads, the r^1 Williams terms), the r^(1/2) Williams terms of both modes
    (on a Griffith crack +0.53 p sqrt(r/a) of sigma_yy ahead) and the r^(-3/2) ones, which take
    up the linear elements' error near a tip (about 0.6 h/r of the K field there, as of a tip
    shifted along the crack) and are then left out. Fewer than MIN_FIT_TRIANGLES triangles: the
    constant terms alone."""
    R = tip_frame(tip.direction)
    cen = disc.pieces.centroid
    d = cen - tip.point
    dist = np.hypot(d[:, 0], d[:, 1])
    ahead = np.cos(np.radians(FIT_DEG)) * dist <= d @ R[0]
    sel = np.flatnonzero(~disc.pieces.cut & (dist >= FIT_INNER_H * problem.h) & (dist <= reach)
                         & ahead & (disc.material >= 0))
    nb = regular_basis(np.zeros((0, 2)), R, reach).shape[-1]
    coef = np.zeros(nb)
    # the constant terms are the integral's: T along the crack, the faces' normal and shear
    # stress across it (the first three functions, xx, yy, xy)
    coef[:3] = rotate_to_global(np.array([[ii.T, ii.face_sigma_22, ii.face_sigma_12]]), R)[0]
    if len(sel) < MIN_FIT_TRIANGLES:
        return RegularStress(R, reach, coef)
    xy = disc.grid.triangle_xy(disc.pieces.tri[sel])                    # (n, 3, 2)
    pts = np.einsum("qk,nkc->nqc", TRI_POINTS, xy)                     # (n, 7, 2)
    singular = k_field_stress(problem, disc, tip, ii, pts.reshape(-1, 2)).reshape(len(sel), -1, 3)
    mean_k = np.einsum("q,nqi->ni", TRI_WEIGHTS, singular)
    reg = piece_stress(disc, problem.D(), sel, piece_u[sel]) - mean_k - coef[:3]   # (n, 3)
    A = regular_basis((cen[sel] - tip.point) @ R.T, R, reach)[:, :, 3:]  # (n, 3, nb - 3)
    w = np.sqrt(disc.pieces.area[sel])[:, None]
    c, *_ = np.linalg.lstsq((A * w[:, :, None]).reshape(-1, nb - 3), (reg * w).reshape(-1),
                            rcond=None)
    coef[3:] = c
    coef[nb - 2:] = 0.0                     # the error term (FIT_ERROR_TERM, the last two)
    return RegularStress(R, reach, coef)


def regular_basis(xl: np.ndarray, frame: np.ndarray, scale: float) -> np.ndarray:
    """The stress fields (m, 3, nbasis) the regular stress is fitted with, in global components
    (xx, yy, xy), at tip coordinates xl (m, 2), lengths in ``scale``: 1, x1, x2 for each
    component (9), then the Williams terms FIT_WILLIAMS and last FIT_ERROR_TERM, mode I and II
    each (``williams_stress``)."""
    x = np.asarray(xl, float) / scale
    m = len(x)
    poly = np.zeros((m, 3, 9))
    for k, f in enumerate((np.ones(m), x[:, 0], x[:, 1])):
        for c in range(3):
            poly[:, c, 3 * k + c] = f
    terms = [williams_stress(x, n, mode) for n in (*FIT_WILLIAMS, FIT_ERROR_TERM) for mode in (1, 2)]
    local = np.stack(terms, axis=-1)                                   # (m, 3, 2 nterms)
    return np.concatenate([poly, rotate_to_global(local, frame)], axis=-1)


def williams_stress(xl: np.ndarray, n: int, mode: int) -> np.ndarray:
    """Term n of the Williams series of a traction-free crack along -x1 (stress ~ r^(n/2 - 1),
    unit coefficient), mode 1 or 2, at tip coordinates xl (m, 2): (m, 3) local s11, s22, s12.
    n = 1 is the K field (K = sqrt(2 pi) times the coefficient; mode 2 with the opposite sign of
    ``williams_fields``), n = 2 mode I the T-stress (4 per unit), integer n / 2 polynomials."""
    r = np.hypot(xl[:, 0], xl[:, 1])
    th = np.arctan2(xl[:, 1], xl[:, 0])
    h, sg = 0.5 * n, (-1.0) ** n
    amp = h * r ** (h - 1.0)
    c1, c3 = np.cos((h - 1.0) * th), np.cos((h - 3.0) * th)
    s1, s3 = np.sin((h - 1.0) * th), np.sin((h - 3.0) * th)
    if mode == 1:
        out = [(2.0 + h + sg) * c1 - (h - 1.0) * c3, (2.0 - h - sg) * c1 + (h - 1.0) * c3,
               (h - 1.0) * s3 - (h + sg) * s1]
    elif mode == 2:
        out = [-(2.0 + h - sg) * s1 + (h - 1.0) * s3, -(2.0 - h + sg) * s1 - (h - 1.0) * s3,
               (h - 1.0) * c3 - (h - sg) * c1]
    else:
        raise ValueError(f"mode must be 1 or 2, not {mode}")
    return amp[:, None] * np.stack(out, axis=1)


def rotate_to_global(local: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Stress components (m, 3, ...) xx, yy, xy from tip axes (rows of ``frame``) to global ones."""
    (a, b), (c, d) = frame                  # e1 = (a, b), e2 = (c, d)
    s11, s22, s12 = local[:, 0], local[:, 1], local[:, 2]
    xx = a * a * s11 + c * c * s22 + 2.0 * a * c * s12
    yy = b * b * s11 + d * d * s22 + 2.0 * b * d * s12
    xy = a * b * s11 + c * d * s22 + (a * d + b * c) * s12
    return np.stack([xx, yy, xy], axis=1)


def k_field_stress(problem: Problem, disc: Discretization, tip: Tip, ii: TipIntegrals,
                   xy: np.ndarray) -> np.ndarray:
    """Global stress (m, 3) of the singular Williams field K_I, K_II of a tip at points xy."""
    R = tip_frame(tip.direction)
    xl = (xy - tip.point) @ R.T
    s = (ii.K_I * williams_fields(xl, 1, 1.0, 1.0)[2] + ii.K_II * williams_fields(xl, 2, 1.0, 1.0)[2])
    g = np.einsum("ai,mab,bj->mij", R, s, R)                          # back to global axes
    return np.stack([g[:, 0, 0], g[:, 1, 1], g[:, 0, 1]], axis=1)


def fit_reach(problem: Problem, r0: float) -> float:
    """Outer radius of the regular-stress fit: FIT_REACH_H h beyond max(r0, FIT_INNER_H h)."""
    return max(r0, FIT_INNER_H * problem.h) + FIT_REACH_H * problem.h


def sampled_sigma_theta(problem: Problem, disc: Discretization, piece_u: np.ndarray, tip: Tip,
                        ii: TipIntegrals, r0: float, theta: np.ndarray) -> np.ndarray:
    """sigma_tt (m,) at distance r0 and angles theta (from the tip direction) of the whole
    stress field: the singular K_I, K_II field plus the fitted regular stress."""
    fit = regular_stress_fit(problem, disc, piece_u, tip, ii, fit_reach(problem, r0))
    ang = tip.direction + np.asarray(theta, float)
    pts = tip.point + r0 * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    xl = np.stack([r0 * np.cos(theta), r0 * np.sin(theta)], axis=1)
    sigma = k_field_stress(problem, disc, tip, ii, pts) + fit.at(xl)
    return tangential_stress(sigma, ang)


def largest_sample(theta: np.ndarray, values: np.ndarray) -> tuple[float, float, bool]:
    """(angle, value, at_edge) of the largest of equally spaced samples, refined by the parabola
    through it and its two neighbours (off the grid's step; at an edge the sample itself)."""
    k = int(np.argmax(values))
    if k in (0, len(values) - 1):
        return float(theta[k]), float(values[k]), True
    a, b, c = values[k - 1], values[k], values[k + 1]
    curv = a - 2.0 * b + c
    s = 0.5 * (a - c) / curv if curv < 0.0 else 0.0
    return (float(theta[k] + s * (theta[k + 1] - theta[k])), float(b - 0.25 * (a - c) * s), False)


def evaluate_tips(problem: Problem, disc: Discretization, piece_u: np.ndarray, method: str,
                  r0: float | None, initial_length: list[float], contact=None,
                  growth_length: float | None = None) -> list[TipState]:
    """Evaluate every tip on the solved state; ``piece_u`` (npieces, 6) for all pieces;
    ``contact``: the converged open-close state (its springs load the crack faces);
    ``growth_length``: the step a growing tip takes (sets the interaction integral's kink)."""
    tips = find_tips(problem)
    radii = [tip_r0(problem, tip, r0, initial_length) for tip in tips]
    if getattr(disc, "split", None) is not None and tips:
        disc, piece_u = _gathered_surroundings(problem, disc, piece_u, tips, radii)
    return [evaluate_tip(problem, disc, piece_u, tip, method, r, contact, growth_length)
            for tip, r in zip(tips, radii)]


def tip_reach(problem: Problem, tip: Tip, r: float) -> float:
    """How far from the tip the pieces its evaluation reads may lie (their centroids): the
    interaction integral's ring (its radius and 1.5 h, ``interaction_integrals``) and the
    regular-stress fit (``regular_stress_fit``), with one h to spare."""
    return max(sif_radius(problem, tip) + 1.5 * problem.h, fit_reach(problem, r)) + problem.h


def _gathered_surroundings(problem: Problem, disc: Discretization, piece_u: np.ndarray,
                           tips: list[Tip], radii: list[float]):
    """On a geometry shared over the ranks: the pieces within reach of the tips, gathered from
    the ranks that own them onto every rank, in one rank's order (so every rank judges the
    tips alike, and as one rank does)."""
    from ..parallel.geometry import gather_pieces
    own = disc.split.owned
    c = disc.pieces.centroid[own]
    near = np.zeros(len(own), dtype=bool)
    for tip, r in zip(tips, radii):
        near |= np.hypot(*(c - tip.point).T) <= tip_reach(problem, tip, r)
    return gather_pieces(disc, piece_u, own[near])


def evaluate_tip(problem: Problem, disc: Discretization, piece_u: np.ndarray, tip: Tip,
                 method: str, r: float, contact=None,
                 growth_length: float | None = None) -> TipState:
    """One tip by one criterion (both start from the interaction integral's K_I, K_II, T).

    ``interaction_integral``: whether it grows from the MTS K_eq; the kink of a step of
    ``growth_length`` from an open tip (K_I > 0) by local symmetry with T
    (``local_symmetry_kink``); the MTS kink for a closed tip or when ``growth_length`` is
    None.

    A closed tip (``tip_is_closed``) has K_I = 0 in both (the faces in contact do not open);
    the integral's value is kept in ``K_I_integral``."""
    mat = problem.materials[problem.body_material[tip.body]]
    radius = sif_radius(problem, tip)
    integral = interaction_integrals(problem, disc, np.arange(len(disc.pieces)), piece_u,
                                     tip.point, tip.direction, radius, contact)
    closed = tip_is_closed(problem, tip, contact)
    ii = replace(integral, K_I=0.0) if closed else integral
    toughness = (mat.fracture_toughness if mat.fracture_toughness is not None
                 else mat.tensile_strength * np.sqrt(2 * np.pi * r)
                 if mat.tensile_strength is not None else None)
    if method == "sampled_stress":
        strength = (mat.fracture_toughness / np.sqrt(2 * np.pi * r)
                    if mat.fracture_toughness is not None else mat.tensile_strength)
        theta = np.radians(SAMPLE_DEG)
        stt = sampled_sigma_theta(problem, disc, piece_u, tip, ii, r, theta)
        kink, smax, edge = largest_sample(theta, stt)
    else:
        # a closing K_I means the faces press on each other: the criterion then sees the
        # shear alone (K_I = 0), not a crack pulled open backwards
        kI_open = max(ii.K_I, 0.0)
        mts = float(kink_angle(kI_open, ii.K_II))
        smax = float(equivalent_sif(kI_open, ii.K_II, mts)) / np.sqrt(2 * np.pi * r)
        # the T term assumes the new segment's faces free, as they are ahead of an open tip;
        # a closed tip (K_I <= 0) kinks in shear by the MTS angle (wing-crack initiation)
        kink = (local_symmetry_kink(ii.K_I, ii.K_II, ii.T, growth_length)
                if growth_length is not None and ii.K_I > 0.0 else mts)
        strength = toughness / np.sqrt(2 * np.pi * r) if toughness is not None else None
        edge = False
    grows = strength is not None and smax >= strength
    return TipState(tip, ii.K_I, ii.K_II, smax, kink,
                    float(strength) if strength is not None else float("inf"), grows,
                    T=ii.T, r0=r, closed=closed, kink_at_edge=edge, radius=radius,
                    K_I_integral=integral.K_I)


def tip_is_closed(problem: Problem, tip: Tip, contact) -> bool:
    """Whether the faces touch next to the tip in the converged contact state: the contact
    point of its crack nearest the tip (within 2 h) is closed. Points that stand for next to
    no length (below MIN_POINT_WEIGHT h: the sliver edges across the crack's strip, a few
    CRACK_GAP h long, where a crack passes through a grid node) carry no spring to speak of
    and are left out: their jump is about 0 and they read open (the dry slope's crack passes
    through the node 0.28 m above its tip: its tip read open, K_I -434 Pa m^0.5, between
    closed faces)."""
    if contact is None:
        return False
    pts = contact.points
    sel = np.flatnonzero((pts.crack == tip.crack) & (pts.weight > MIN_POINT_WEIGHT * problem.h))
    if len(sel) == 0:
        return False
    d = np.hypot(*(pts.xy[sel] - tip.point).T)
    k = int(np.argmin(d))
    return bool(d[k] <= 2.0 * problem.h and contact.state[sel[k]] != 0)

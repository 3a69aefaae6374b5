"""Crack tips: where they are, and whether and where they grow (maximum tangential stress).

Two ways to evaluate a tip (SCENE.md [fracture] method):

- ``sampled_stress`` (Lin & Ku): the tangential stress sigma_tt on a circle of radius r0 around
  the tip (at least 1.5 h: closer, the smoothed field cannot tell the tip's surroundings apart), from the cover-averaged stress field (each cover takes the area-weighted mean of its
  pieces' constant stresses; a point's stress is the partition-of-unity blend of its piece's
  three covers, so the field is continuous but does not cross cracks). The largest sigma_tt over
  the directions ahead of the tip gives the kink; growth when it reaches the strength
  (tensile_strength, or K_IC / sqrt(2 pi r0) when a toughness is given).
- ``interaction_integral``: K_I, K_II by the domain interaction integral, then the closed-form
  MTS kink and K_eq; growth when K_eq >= K_IC (K_IC = fracture_toughness, or
  tensile_strength * sqrt(2 pi r0)). sigma_theta_max is reported as K_eq / sqrt(2 pi r0). A
  negative K_I (faces pressed together) enters the criterion as 0: the kink is then the
  shear one (up to 70.5 degrees), never a crack turned backwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..discretize import Discretization
from ..fields import piece_stress
from ..geometry.grid import barycentric
from ..problem import Problem
from .criterion import equivalent_sif, kink_angle
from .sif import stress_intensity

#: directions sampled around a tip by sampled_stress: ahead of the crack. Behind +-90 deg the
#: smoothed stress next to the faces still carries the stress ahead (the tip's covers span
#: both faces), and MTS kinks of a tensile crack stay within +-70.5 deg anyway.
SAMPLE_DEG = np.linspace(-90.0, 90.0, 181)
#: the smoothed stress cannot resolve distances below the tip triangle: sample at least here
MIN_SAMPLE_H = 1.5
#: interaction-integral radius in mesh sizes (kept below 0.8 of the crack length)
SIF_RADIUS_H = 4.0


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

    def record(self) -> dict:
        """The summary.json entry."""
        return {"crack": self.tip.crack, "point": self.tip.point.tolist(),
                "direction_deg": float(np.degrees(self.tip.direction)),  # atan2: (-180, 180]
                "K_I": self.K_I, "K_II": self.K_II,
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


def cover_stress(disc: Discretization, D: np.ndarray, piece_u: np.ndarray) -> np.ndarray:
    """Area-weighted mean (ncovers, 3) of the constant stresses of each cover's pieces."""
    pieces = np.arange(len(disc.pieces))
    s = piece_stress(disc, D, pieces, piece_u)
    w = np.repeat(disc.pieces.area, 3)
    pc = disc.covers.piece_covers.ravel()
    total = np.bincount(pc, weights=w, minlength=disc.covers.n)
    out = np.stack([np.bincount(pc, weights=w * np.repeat(s[:, i], 3), minlength=disc.covers.n)
                    for i in range(3)], axis=1)
    return out / np.maximum(total, np.finfo(float).tiny)[:, None]


def smoothed_stress_at(disc: Discretization, covers_sigma: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Cover-averaged stress (m, 3) at points; NaN outside the material."""
    p = pieces_at(disc, xy)
    out = np.full((len(xy), 3), np.nan)
    ok = p >= 0
    phi = barycentric(disc.grid.triangle_xy(disc.pieces.tri[p[ok]]), xy[ok])
    out[ok] = np.einsum("mk,mki->mi", phi, covers_sigma[disc.covers.piece_covers[p[ok]]])
    return out


def tangential_stress(sigma: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """sigma_tt (m,) of stresses (m, 3) on the radial line at absolute angle ``angle``."""
    c, s = np.cos(angle), np.sin(angle)
    return sigma[:, 0] * s * s + sigma[:, 1] * c * c - 2.0 * sigma[:, 2] * s * c


def tip_r0(problem: Problem, tip: Tip, r0: float | None, initial_length: list[float]) -> float:
    """r0 of the scene, or 0.1 x half the crack's initial length."""
    return float(r0) if r0 is not None else 0.05 * initial_length[tip.crack]


def sampling_radius(problem: Problem, r0: float) -> float:
    """Where sampled_stress samples: r0, but no closer to the tip than MIN_SAMPLE_H * h."""
    return max(r0, MIN_SAMPLE_H * problem.h)


def evaluate_tips(problem: Problem, disc: Discretization, piece_u: np.ndarray, method: str,
                  r0: float | None, initial_length: list[float]) -> list[TipState]:
    """Evaluate every tip on the solved state; ``piece_u`` (npieces, 6) for all pieces."""
    tips = find_tips(problem)
    if not tips:
        return []
    D = problem.D()
    sigma_c = cover_stress(disc, D, piece_u) if method == "sampled_stress" else None
    states = []
    for tip in tips:
        mat = problem.materials[problem.body_material[tip.body]]
        r = tip_r0(problem, tip, r0, initial_length)
        if method == "sampled_stress":
            rs = sampling_radius(problem, r)
            strength = (mat.fracture_toughness / np.sqrt(2 * np.pi * rs)
                        if mat.fracture_toughness is not None else mat.tensile_strength)
            theta = np.radians(SAMPLE_DEG)
            ang = tip.direction + theta
            pts = tip.point + rs * np.stack([np.cos(ang), np.sin(ang)], axis=1)
            stt = tangential_stress(smoothed_stress_at(disc, sigma_c, pts), ang)
            k = int(np.nanargmax(stt)) if np.isfinite(stt).any() else len(theta) // 2
            smax, kink = float(stt[k]) if np.isfinite(stt[k]) else 0.0, float(theta[k])
            kI = kII = None
        else:
            toughness = (mat.fracture_toughness if mat.fracture_toughness is not None
                         else mat.tensile_strength * np.sqrt(2 * np.pi * r))
            radius = min(SIF_RADIUS_H * problem.h, 0.8 * crack_length(problem.cracks[tip.crack].points))
            kI, kII = stress_intensity(problem, disc, np.arange(len(disc.pieces)), piece_u,
                                       tip.point, tip.direction, radius)
            # a closing K_I means the faces press on each other: the criterion then sees the
            # shear alone (K_I = 0), not a crack pulled open backwards
            kI_open = max(float(kI), 0.0)
            kink = float(kink_angle(kI_open, kII))
            k_eq = float(equivalent_sif(kI_open, kII, kink))
            smax = k_eq / np.sqrt(2 * np.pi * r)
            strength = toughness / np.sqrt(2 * np.pi * r)
            kI, kII = float(kI), float(kII)
        grows = strength is not None and smax >= strength
        states.append(TipState(tip, kI, kII, smax, kink,
                               float(strength) if strength is not None else float("inf"), grows))
    return states

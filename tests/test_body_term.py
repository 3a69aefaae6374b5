"""The interaction integral's body-force term converges (pmm.fracture.sif._fan_quadrature).

The term -int b . u^aux_,1 q dA has r^-1/2 (Williams) and r^-1 (point force) integrands at the
tip. For a straight crack along -x1 and a constant b over the whole disc it equals, integrated
by parts, int (b . u^aux) q_,1 dA over the ring r_in < r < r_out, where nothing is singular:
a polar Gauss rule gives it to round-off. The rule this replaced (wedges at the tip,
constrained Delaunay, degree 5 per triangle) was 1.3e-3 off in the mode I term of BENCHMARKS
19 at h = 0.1 and left a point-force term of 6e-7 where the exact one is 0.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

from pmm.discretize import discretize
from pmm.fracture import sif
from pmm.fracture.tips import find_tips
from pmm.verify import builders as B

E, NU = 1.0e7, 0.2
MU, KAPPA = E / (2 * (1 + NU)), 3 - 4 * NU


def by_parts(b_local: np.ndarray, r_in: float, r_out: float) -> np.ndarray:
    """int_ring (b . u^aux) q_,1 dA (3,) for a constant b (tip coordinates)."""
    xg, wg = np.polynomial.legendre.leggauss(300)
    xr, wr = np.polynomial.legendre.leggauss(20)
    r = r_in + (r_out - r_in) * 0.5 * (xr + 1)
    th, rr = np.meshgrid(np.pi * xg, r, indexing="ij")
    w = (np.outer(np.pi * wg, (r_out - r_in) * 0.5 * wr) * rr).ravel()
    xl = np.stack([rr * np.cos(th), rr * np.sin(th)], -1).reshape(-1, 2)
    dq1 = -xl[:, 0] / (np.hypot(*xl.T) * (r_out - r_in))
    return np.array([np.sum(w * dq1 * (u @ b_local))
                     for u, _, _ in sif._aux_fields(xl, MU, KAPPA, th.ravel())])


def fan_term(polys, tip, R, b_local, r_in, r_out, branch=None) -> np.ndarray:
    pts, w, _, theta = sif._fan_quadrature(np.asarray(polys, dtype=object), tip, R, r_in,
                                           r_out, 1e-12, branch)
    xl = (pts - tip) @ R.T
    q, _ = sif._weight(xl, r_in, r_out)
    return np.array([-np.sum(w * q * (g[:, :, 0] @ b_local))
                     for _, g, _ in sif._aux_fields(xl, MU, KAPPA, theta)])


def cracked_triangles(n: int, size: float, offset, tip, R) -> np.ndarray:
    """The square [-size, size]^2 + offset cut into 2 n^2 right triangles, those the crack
    (along -x1 from the tip) crosses cut along it, as pieces are; a triangle that holds the
    tip stays whole."""
    x = np.linspace(-size, size, n + 1)
    X, Y = np.meshgrid(x, x, indexing="ij")
    P = np.stack([X, Y], -1) + np.asarray(offset)
    a, b, c, d = P[:-1, :-1], P[1:, :-1], P[1:, 1:], P[:-1, 1:]
    tri = np.concatenate([np.stack([a, b, c], -2).reshape(-1, 3, 2),
                          np.stack([a, c, d], -2).reshape(-1, 3, 2)])
    polys = shapely.polygons(np.concatenate([tri, tri[:, :1]], axis=1))
    L = 4 * size
    crack = shapely.LineString([tip, tip - L * R[0]])
    cut = shapely.intersects(polys, crack) & ~shapely.contains(polys, shapely.Point(tip))
    halves = [shapely.Polygon(tip + np.array(c, float) @ R)
              for c in ([(-L, 0), (L, 0), (L, L), (-L, L)], [(-L, -L), (L, -L), (L, 0), (-L, 0)])]
    parts = [polys[~cut]] + [shapely.intersection(polys[cut], hp) for hp in halves]
    return shapely.get_parts(np.concatenate(parts))


@pytest.mark.parametrize("tip_inside", [True, False])
def test_fan_rule_is_exact_for_a_constant_body_force(tip_inside):
    """A disc of radius 1 over right triangles of 0.25 (the tip inside one, or on a vertex),
    the crack along 40 degrees behind the tip, b oblique to it: the three terms to 1e-10 of
    the largest (the point force's is 0: a constant b over the disc gives no T term)."""
    tip = np.array([0.3, -0.2])
    R = sif.tip_frame(np.radians(220.0))
    offset = tip + (np.array([0.0123, 0.0471]) if tip_inside else 0.0)
    polys = cracked_triangles(10, 1.25, offset, tip, R)
    b_local = R @ np.array([3.0e3, -2.0e4])
    ref = by_parts(b_local, 0.5, 1.0)
    got = fan_term(polys, tip, R, b_local, 0.5, 1.0)
    assert np.all(np.abs(got - ref) < 1e-10 * np.max(np.abs(ref)))
    assert np.all(np.abs(ref[:2]) > 0.1 * np.max(np.abs(ref)))  # b along and across the crack


def test_benchmark_19_body_term_by_parts():
    """BENCHMARKS 19 (h = 0.1, gravity along the crack and a sideways body force) on pmm's
    own pieces: the three terms against the by-parts values to 1e-6 of the largest (the mode I
    and II terms to 1e-12; the point force's, exactly 0, is 2e-7: the pieces leave the crack's
    thin strip out of the disc). The old rule: mode I 1.3e-3 off."""
    g = 0.5 * B.HYDRO["gamma"]
    p = dataclasses.replace(B.hydro_edge_crack(0.1),
                            body_force=lambda x: np.tile([g, 0.0], (len(x), 1)))
    disc = discretize(p)
    (tip,) = find_tips(p)
    pt, R = np.asarray(tip.point, float), sif.tip_frame(tip.direction)
    for r_out in (0.3, 0.4):
        got = sif._body_term(p, disc, np.arange(len(disc.pieces)), pt, R, 0.5 * r_out, r_out,
                             MU, KAPPA)
        ref = by_parts(R @ np.array([g, -B.HYDRO["gamma"]]), 0.5 * r_out, r_out)
        assert np.all(np.abs(got - ref) < 1e-6 * np.max(np.abs(ref)))

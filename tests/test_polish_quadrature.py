"""The interaction integral's quadrature does not hang on round-off of the geometry.

Its parts (a piece clipped by the ring or by a wedge at the tip) were triangulated by
constrained Delaunay as they came. A convex part with co-circular vertices (an isosceles
trapezoid: a grid triangle cut by the horizontal ray of the wedges through the tip) has two
Delaunay triangulations, and which one came out was decided by the round-off of its
coordinates: the held cut of tests/test_cutoff, whose crack paths on 1 and 2 ranks agree to
3e-13 m, took the other diagonal in one part 1.1 m from the tip at its fourth event, moving
the body-force term by 6e-6 and K_II by 3e-7 of itself; the path then differed by 1.7e-7 m
and the factor of safety by 7.7e-5 (12.048622 against 12.048544). The parts are now snapped
to a grid of SNAP h before they are triangulated.
"""

from __future__ import annotations

import numpy as np
import shapely

from pmm.fracture import sif

#: the trapezoid (an isosceles one, 0.8 m wide) and the tip of that event
TRAPEZOID = np.array([[23.2173, 5.57166258], [22.4173, 5.57166258],
                      [22.57125712, 5.83832414], [23.06334288, 5.83832414]])
TIP = np.array([21.35621371, 5.83832414])


def near_singular_integral(xy: np.ndarray) -> float:
    """The quadrature of r^-1.5 from the tip over the polygon ``xy``."""
    poly = np.array([shapely.Polygon(xy)], dtype=object)
    p, w, owner = sif._triangle_quadrature(poly, np.zeros(1, np.int64), sif.SNAP * 0.8)
    assert np.all(owner == 0)
    assert abs(np.sum(w) / shapely.area(poly[0]) - 1) < 1e-8
    return float(np.sum(w / np.hypot(*(p - TIP).T) ** 1.5))


def test_a_cocircular_part_moved_by_round_off_is_integrated_alike():
    """Moved by 3e-13 m (the paths' difference between rank counts) the trapezoid gives the
    same quadrature (it differed by up to 2.2e-6 of itself: the other diagonal)."""
    ref = near_singular_integral(TRAPEZOID)
    rng = np.random.default_rng(1)
    for _ in range(40):
        moved = TRAPEZOID + 3e-13 * rng.standard_normal(TRAPEZOID.shape)
        assert abs(near_singular_integral(moved) / ref - 1) < 1e-12

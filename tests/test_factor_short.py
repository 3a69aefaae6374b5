"""The factor of safety does not stand a block on a facet below the mesh's resolution."""

from __future__ import annotations

import numpy as np

from pmm.stability import factor_of_safety, without_short_segments

FACE_TOP = np.array([-7.2794046853, 20.0])            # a 70 degree face down to the toe (0, 0)
CRACK = np.array([[-17.1377760809, 20.0], [-17.1377760809, 12.0]])
PLANE_END = np.array([-0.0409576022, 0.0286788218])   # where the 35 degree plane stops
ON_FACE = np.array([-0.0097, 0.0097 * 20.0 / 7.2794046853])   # 3 cm on, at the face


def _factor(surface, inset):
    mass = np.vstack([surface, FACE_TOP])
    n = len(surface) - 1
    return factor_of_safety(mass, surface, np.full(n, 15e3), np.full(n, np.tan(np.radians(32))),
                            np.zeros(len(surface)), 26e3, inset=inset)


def test_a_centimetre_step_at_the_toe_is_not_a_seat():
    """A growth step that met the face 3 cm from where the plane stopped leaves a near-flat
    facet: as a rigid-block seat it held the block at 1.7 times the planar factor. Merged
    into the plane (facets shorter than the contact inset, half a mesh size), the factor is
    the plane's (Hoek & Bray's form) to the facet's size."""
    with_facet = np.vstack([CRACK, PLANE_END, ON_FACE])
    plane = np.vstack([CRACK, ON_FACE])
    reference = _factor(plane, 0.5)
    assert reference.method.startswith("planar")
    merged = _factor(with_facet, 0.5)
    assert merged.method.startswith("planar")
    assert abs(merged.factor / reference.factor - 1) < 1e-3
    assert _factor(with_facet, 0.0).factor > 1.2 * reference.factor    # the seat, unmerged


def test_merging_keeps_the_ends_and_the_longer_strength():
    pts = np.array([[0.0, 0.0], [0.01, 0.0], [1.0, -1.0], [2.0, -1.0], [2.0, -1.005]])
    c, t = np.array([1.0, 2.0, 3.0, 4.0]), np.array([0.1, 0.2, 0.3, 0.4])
    p = np.arange(5.0)
    q, c2, t2, p2 = without_short_segments(pts, c, t, p, 0.1)
    assert np.array_equal(q[[0, -1]], pts[[0, -1]])
    assert np.array_equal(q, pts[[0, 2, 4]])
    assert np.array_equal(c2, [2.0, 3.0]) and np.array_equal(t2, [0.2, 0.3])
    assert np.array_equal(p2, [0.0, 2.0, 4.0])
    assert without_short_segments(pts, c, t, p, 0.0)[0] is pts

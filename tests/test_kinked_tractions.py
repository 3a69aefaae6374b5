"""Spring tractions on a kinked crack: fitted along the crack in the local frame (normal and
tangential components), so that the fit and its extension to a tip past a kink carry the
contact stress, not the previous segment's direction.

Fitted in global components, the last segment of examples/slope_slanted.toml's path (a
1.2 m segment after a 70 degree kink, its last 0.6 m skipped at the tip) took its end value from
the segment before: its path zig-zagged (-118, -47, -118 degrees at events 5-7); in the local
frame it runs -101, -93, -86.
"""

from __future__ import annotations

import numpy as np

from pmm.fracture.faces import ContactTractions


def _kinked(polyline: np.ndarray, sigma: float, s_points: np.ndarray):
    """Points along ``polyline`` at arc lengths ``s_points`` carrying a uniform compression
    sigma on the left face (traction -sigma times the left normal), in local components."""
    local = np.tile([-sigma, 0.0], (len(s_points), 1))
    return ContactTractions(s_points, local, np.ones(len(s_points), bool),
                            np.full(len(s_points), 0.1), 0.4, polyline)


def test_uniform_compression_follows_the_kink():
    """A uniform compression on an L-shaped crack (4 m along x, then 1.2 m down, the last
    0.6 m without points): the traction at the tip is -sigma times the last segment's normal."""
    poly = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, -1.2]])
    s = np.arange(0.05, 4.6, 0.1)                  # the last 0.6 m left out, as at a tip
    t = _kinked(poly, 1.0e5, s)
    tip = t.at(np.array([5.2]))[0]
    # left normal of the downward segment (direction (0, -1)) is (1, 0)
    assert np.allclose(tip, [-1.0e5, 0.0], atol=1e-6 * 1.0e5)
    first = t.at(np.array([1.0]))[0]               # on the first segment: normal (0, 1)
    assert np.allclose(first, [0.0, -1.0e5], atol=1e-6 * 1.0e5)


def test_global_components_would_carry_the_first_direction():
    """The same points given in global components (no polyline) carry the first segment's
    traction onto the second: the reason for the local frame."""
    poly = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, -1.2]])
    s = np.arange(0.05, 4.6, 0.1)
    normal = np.where((s < 4.0)[:, None], [0.0, 1.0], [1.0, 0.0])
    glob = ContactTractions(s, -1.0e5 * normal, np.ones(len(s), bool), np.full(len(s), 0.1), 0.4)
    tip = glob.at(np.array([5.2]))[0]
    assert not np.allclose(tip, [-1.0e5, 0.0], atol=0.05 * 1.0e5)

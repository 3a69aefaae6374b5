"""Maximum tangential stress criterion (Erdogan & Sih 1963) in closed form and at a distance r0.

Angles are measured from the crack's direction at the tip, counter-clockwise positive. A
positive K_II (the Williams mode II sign convention) kinks the crack clockwise: theta_c < 0.

The generalized criterion (Smith, Ayatollahi & Pavier 2001) adds the T-stress term of the
Williams series at the sampling distance r0:

    sigma_tt(r0, theta) = cos(theta/2) [K_I cos^2(theta/2) - 1.5 K_II sin(theta)] / sqrt(2 pi r0)
                          + T sin^2(theta).

A straight growth step of finite length l sees more than the K field: over l the T-stress
(the stress along the crack) loads the new segment too. ``local_symmetry_kink`` chooses the step
so that the new tip is in pure mode I to first order (the principle of local symmetry; Cotterell
& Rice 1980), with the kinked crack's k_II for a straight kink of length l at angle theta:

    k_II(theta) = cos(theta/2)/2 [K_I sin(theta) + K_II (3 cos(theta) - 1)]
                  - T sqrt(8 l / pi) sin(theta) cos(theta).

The K part vanishes exactly at the MTS angle (its zero is the MTS condition), so for l -> 0 or
T = 0 the step is the MTS one; a compressive T (T < 0) shortens the kink, a tensile T lengthens it.

Everything is numpy and broadcasts over array arguments, except ``local_symmetry_kink``.
"""

from __future__ import annotations

import numpy as np


def kink_angle(K_I, K_II):
    """theta_c = 2 atan[(K_I - sqrt(K_I^2 + 8 K_II^2)) / (4 K_II)]; 0 where K_II = 0.

    For K_I <= 0 with K_II != 0 the same formula gives the pure-shear-like branch (|theta| up to
    70.5 deg at K_I = 0, larger under closing K_I); the angle always has the sign of -K_II.
    """
    K_I, K_II = np.broadcast_arrays(np.asarray(K_I, float), np.asarray(K_II, float))
    root = np.sqrt(K_I**2 + 8.0 * K_II**2)
    safe = np.where(K_II == 0.0, 1.0, K_II)
    theta = 2.0 * np.arctan((K_I - root) / (4.0 * safe))
    theta = np.where(K_II == 0.0, 0.0, theta)
    return theta[()] if theta.ndim == 0 else theta


def equivalent_sif(K_I, K_II, theta):
    """K_eq = cos(theta/2) [K_I cos^2(theta/2) - 1.5 K_II sin(theta)] (= sqrt(2 pi r) sigma_tt)."""
    c = np.cos(0.5 * np.asarray(theta, float))
    return c * (np.asarray(K_I, float) * c**2 - 1.5 * np.asarray(K_II, float) * np.sin(theta))


def sigma_theta(K_I, K_II, T, r0, theta):
    """Tangential stress sigma_tt at (r0, theta) of the K_I, K_II and T terms of the Williams series."""
    theta = np.asarray(theta, float)
    return (equivalent_sif(K_I, K_II, theta) / np.sqrt(2.0 * np.pi * r0)
            + np.asarray(T, float) * np.sin(theta) ** 2)


def max_sigma_theta(K_I, K_II, T=0.0, r0=1.0, n_grid: int = 721, refine: int = 40):
    """(theta_max, sigma_max): the direction in (-pi, pi) of the largest sigma_tt at r0, and its value.

    A fine grid over (-pi, pi) brackets the maximum, then golden-section steps refine it, all
    vectorized over the (broadcast) inputs. With T = 0 it reproduces ``kink_angle`` (for K_I > 0).
    """
    K_I, K_II, T, r0 = np.broadcast_arrays(*(np.asarray(a, float) for a in (K_I, K_II, T, r0)))
    shape = K_I.shape
    ki, kii, t, r = (a.reshape(-1, 1) for a in (K_I, K_II, T, r0))
    grid = np.linspace(-np.pi, np.pi, n_grid + 2)[1:-1]
    vals = sigma_theta(ki, kii, t, r, grid[None, :])
    k = np.argmax(vals, axis=1)
    step = grid[1] - grid[0]
    lo = np.maximum(grid[k] - step, -np.pi)
    hi = np.minimum(grid[k] + step, np.pi)
    g = 0.5 * (np.sqrt(5.0) - 1.0)
    ki, kii, t, r = (a[:, 0] for a in (ki, kii, t, r))
    for _ in range(refine):
        a = hi - g * (hi - lo)
        b = lo + g * (hi - lo)
        fa = sigma_theta(ki, kii, t, r, a)
        fb = sigma_theta(ki, kii, t, r, b)
        left = fa > fb
        hi = np.where(left, b, hi)
        lo = np.where(left, lo, a)
    theta = 0.5 * (lo + hi)
    smax = sigma_theta(ki, kii, t, r, theta)
    theta, smax = theta.reshape(shape), smax.reshape(shape)
    if theta.ndim == 0:
        return float(theta), float(smax)
    return theta, smax


#: angles (rad) searched by local_symmetry_kink from 0 towards the kink's side (to 90 degrees)
_PLS_GRID = np.linspace(0.0, 0.5 * np.pi, 1801)


def kinked_k_ii(K_I, K_II, T, length, theta):
    """k_II at the tip of a straight kink of ``length`` at ``theta`` from a tip with K_I, K_II
    and T (Cotterell & Rice 1980, first order; see the module docstring)."""
    theta = np.asarray(theta, float)
    return (0.5 * np.cos(0.5 * theta) * (K_I * np.sin(theta) + K_II * (3.0 * np.cos(theta) - 1.0))
            - T * np.sqrt(8.0 * length / np.pi) * np.sin(theta) * np.cos(theta))


def local_symmetry_kink(K_I: float, K_II: float, T: float, length: float) -> float:
    """The kink angle (rad) of a straight step of ``length`` whose tip has k_II = 0 to first
    order: the first zero of ``kinked_k_ii`` from 0 towards the side of -K_II (the MTS side),
    within 90 degrees. K_I enters as given (pass max(K_I, 0) for a closed tip); length 0 or
    T = 0 gives the MTS angle."""
    if K_II == 0.0:
        return 0.0
    side = -np.sign(K_II)
    theta = side * _PLS_GRID
    f = kinked_k_ii(K_I, K_II, T, length, theta)
    change = np.flatnonzero(np.sign(f[1:]) != np.sign(f[:-1]))
    if len(change) == 0:
        return float(theta[-1])
    k = int(change[0])
    lo, hi = theta[k], theta[k + 1]
    flo = f[k]
    for _ in range(50):                    # bisection to machine precision on the bracket
        mid = 0.5 * (lo + hi)
        fm = float(kinked_k_ii(K_I, K_II, T, length, mid))
        if np.sign(fm) == np.sign(flo):
            lo, flo = mid, fm
        else:
            hi = mid
    return float(0.5 * (lo + hi))

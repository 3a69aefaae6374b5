"""Maximum tangential stress criterion (Erdogan & Sih 1963) in closed form and at a distance r0.

Angles are measured from the crack's direction at the tip, counter-clockwise positive. A
positive K_II (the Williams mode II sign convention) kinks the crack clockwise: theta_c < 0.

The generalized criterion (Smith, Ayatollahi & Pavier 2001) adds the T-stress term of the
Williams series at the sampling distance r0:

    sigma_tt(r0, theta) = cos(theta/2) [K_I cos^2(theta/2) - 1.5 K_II sin(theta)] / sqrt(2 pi r0)
                          + T sin^2(theta).

Everything is numpy and broadcasts over array arguments.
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

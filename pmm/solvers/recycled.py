"""GCR whose search directions are kept from one solve to the next (numpy only).

The dynamic stage solves (B + C) x = b again and again: B (the stiffness and mass of a time
step) stays, the contact springs C change by a few pairs from one open-close iteration to the
next and slightly from one step to the next, and the right-hand side changes every time (the
rotation correction's fixed point). The preconditioner P is the factored operator of some
earlier springs, so P^-1 (B + C) is the identity plus a low-rank part, and the directions that
an earlier solve found (z = P^-1 r) span most of what any later one needs. So the directions
z are kept with their B z, and for the springs of a solve the pair (U, W = (B + C) U, W
orthonormal) is made from them by products with C alone (cheap: 12 x 12 blocks) and one QR;
a solve projects its residual on W first (no back-substitution) and adds directions only for
what is left. In exact arithmetic this is the minimal residual over the kept directions plus
the new ones, like GMRES; the stopping test is the same relative residual.

Every number is a global array, the same on every rank (the products and back-substitutions
are the caller's), so all ranks take the same iterations.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

Apply = Callable[[np.ndarray], np.ndarray]

#: a kept direction whose product is this small against the largest (relative, in the QR)
#: adds nothing: it is dropped
DEPENDENT = 1e-10


class RecycledGCR:
    """Directions kept for an operator B + C whose B stays (``reset`` when B changes)."""

    def __init__(self, n: int, max_vectors: int):
        self.n, self.max = n, max_vectors
        self.Z = np.empty((max_vectors, n))     # kept directions (rows)
        self.BZ = np.empty((max_vectors, n))    # B times them
        self.k = 0
        self._key = None                        # the springs U, W were made for
        self.U = self.W = np.empty((0, n))

    def reset(self) -> None:
        self.k, self._key = 0, None
        self.U = self.W = np.empty((0, self.n))

    def _basis(self, springs: Apply, key) -> None:
        """U, W = (B + C) U orthonormal, from the kept directions, for the springs ``key``."""
        if self._key is key:
            return
        self._key = key
        if self.k == 0:
            self.U = self.W = np.empty((0, self.n))
            return
        Z, W = self.Z[:self.k], self.BZ[:self.k] + springs(self.Z[:self.k])
        Q, R = np.linalg.qr(W.T)
        d = np.abs(np.diag(R))
        keep = d > DEPENDENT * d.max()
        if not keep.all():          # drop what the others already span, then once more
            self._keep(np.flatnonzero(keep))
            return self._basis(springs, key)
        self.W = Q.T.copy()
        from scipy.linalg import solve_triangular   # here: 8 MiB of every process at import

        self.U = solve_triangular(R, Z, trans="T")

    def _keep(self, idx: np.ndarray) -> None:
        """Keep only the directions ``idx`` (in that order)."""
        self.Z[:len(idx)], self.BZ[:len(idx)] = self.Z[idx], self.BZ[idx]
        self.k = len(idx)
        self._key = None

    def solve(self, base: Apply, springs: Apply, key, prec: Apply, b: np.ndarray,
              x0: np.ndarray, rtol: float, maxit: int) -> tuple[np.ndarray, int | None]:
        """x with (base + springs) x = b from x0; ``key`` names the springs (the same object
        for the same springs), prec an approximate inverse. Returns (x, the directions added),
        (x0, None) when ``maxit`` new ones did not reach ``rtol`` of |b|."""
        tol = rtol * (float(np.linalg.norm(b)) or 1.0)
        r = b - base(x0) - springs(x0)
        x = x0.copy()
        self._basis(springs, key)
        if len(self.W):
            y = self.W @ r
            x += y @ self.U
            r -= y @ self.W
        added = 0
        while float(np.linalg.norm(r)) > tol:
            if added == maxit:
                return x0, None
            if self.k == self.max:          # full: start the kept directions again
                self.reset()
            z = prec(r)
            bz = base(z)
            w = bz + springs(z)
            u = z.copy()
            if len(self.W):
                for _ in range(2):          # classical Gram-Schmidt, twice
                    h = self.W @ w
                    w -= h @ self.W
                    u -= h @ self.U
            norm = float(np.linalg.norm(w))
            if norm == 0.0:
                return x0, None
            w /= norm
            u /= norm
            self.Z[self.k], self.BZ[self.k] = z, bz
            self.k += 1
            self.W, self.U = np.vstack([self.W, w]), np.vstack([self.U, u])
            a = float(w @ r)
            x += a * u
            r -= a * w
            added += 1
        self._key = key
        return x, added

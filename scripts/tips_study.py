"""The tip quantities against the growth step and on kinked closed cracks (serial, small).

    python scripts/tips_study.py steps griffith 0.1 [jitter_deg]   # BENCHMARKS 6, h = a/10
    python scripts/tips_study.py steps edge 0.05 [jitter_deg]      # BENCHMARKS 7, h = a/10
    python scripts/tips_study.py kinked 70 0.3 0.1 0.05 0.025      # BENCHMARKS 12, kinked

``steps``: the crack's last 5 h at each tip grown in steps of l = 0.05 to 5 h (turning
+-jitter_deg from the line, alternately); K_I against the benchmark on the ring the old rule took
(min(4 h, 0.8 L, 0.9 l), which holds no kink: the old integral's value) and on ``sif_radius``.
``kinked``: BENCHMARKS 12's closed friction crack with an arm 1.7 a long at beta1 degrees and a
last segment Ls along x; K_II / (tau - mu sigma) sqrt(pi a) at both tips, and over rings 2-6 h.
"""

from __future__ import annotations

import sys
from dataclasses import replace

import numpy as np

from pmm.fracture.sif import interaction_integrals
from pmm.fracture.tips import crack_length, find_tips, sif_radius
from pmm.verify import builders as B, cases, exact
from pmm.verify.solve import solve, solve_contact

STEPS_H = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 3.0, 5.0)
GROWN_H = 5.0


def _path(start, direction, n, l, jitter):
    pts, p = [], np.asarray(start, float)
    for k in range(n):
        a = direction + np.radians(jitter) * (1 if k % 2 == 0 else -1)
        p = p + l * np.array([np.cos(a), np.sin(a)])
        pts.append(p)
    return np.array(pts)


def steps(case: str, h: float, jitter: float = 0.0) -> None:
    for lh in STEPS_H:
        l, n = lh * h, max(1, int(round(GROWN_H / lh)))
        if case == "griffith":
            P = B.griffith(h)
            c = np.asarray(P.cracks[0].points)
            a, ctr = B.GRIFFITH["a"], 0.5 * (c[0] + c[1])
            a0 = a - n * l
            right = _path(ctr + [a0, 0], 0.0, n, l, jitter)
            left = _path(ctr - [a0, 0], np.pi, n, l, jitter)
            pts = np.vstack([left[::-1], [ctr - [a0, 0], ctr + [a0, 0]], right])
            K0 = exact.griffith_K(B.GRIFFITH["p"], a)
        else:
            P = B.edge_crack(h)
            c = np.asarray(P.cracks[0].points)
            a = B.EDGE["ratio"] * B.EDGE["W"]
            a0 = a - n * l
            pts = np.vstack([[c[0], c[0] + [a0, 0]], _path(c[0] + [a0, 0], 0.0, n, l, jitter)])
            K0 = B.EDGE["s"] * np.sqrt(np.pi * a) * exact.brown_srawley(B.EDGE["ratio"])
        P = replace(P, cracks=[replace(P.cracks[0], points=pts)])
        sol = solve(P)
        row = []
        for tip in find_tips(P):
            radii = (min(4 * h, 0.8 * crack_length(pts), 0.9 * l), sif_radius(P, tip))
            k = [interaction_integrals(P, sol.disc, np.arange(len(sol.disc.pieces)), sol.piece_u,
                                       tip.point, tip.direction, r) for r in radii]
            row.append(f"old ring {radii[0] / h:.3f} h: K_I {k[0].K_I / K0 - 1:+.2%}; "
                       f"ring {radii[1] / h:.2f} h: K_I {k[1].K_I / K0 - 1:+.2%}, "
                       f"K_II {k[1].K_II / K0:+.4f} K0")
        print(f"{case} h = {h:g}, l = {lh:g} h, jitter {jitter:g} deg: " + " | ".join(row),
              flush=True)


def kinked(beta1: float, Ls: float, hs) -> None:
    F = B.FRICTION
    ref = B.friction_driving_shear() * np.sqrt(np.pi * F["a"])
    for h in hs:
        P = B.sheared_crack(h)
        p2 = np.asarray(F["centre"], float) + [Ls / 2 + 0.65, 0.0]
        p1 = p2 - [Ls, 0.0]
        p0 = p1 - 1.7 * np.array([np.cos(np.radians(beta1)), np.sin(np.radians(beta1))])
        P = replace(P, cracks=[replace(P.cracks[0], points=np.array([p0, p1, p2]))])
        s = solve_contact(P, cases._friction_law(h))
        out = []
        for st in s.tips("interaction_integral"):
            rings = [interaction_integrals(P, s.disc, np.arange(len(s.disc.pieces)), s.piece_u,
                                           st.tip.point, st.tip.direction, k * h, s.contact).K_II
                     for k in (2, 3, 4, 6)]
            out.append(f"tip ({st.tip.point[0]:.2f}, {st.tip.point[1]:.2f}) closed {st.closed}: "
                       f"K_II {st.K_II / ref:+.4f}, rings 2-6 h "
                       + ", ".join(f"{v / ref:+.3f}" for v in rings))
        print(f"beta1 {beta1:g}, Ls {Ls:g}, h {h:g}: " + " | ".join(out), flush=True)


if __name__ == "__main__":
    if sys.argv[1] == "steps":
        steps(sys.argv[2], float(sys.argv[3]), float(sys.argv[4]) if len(sys.argv) > 4 else 0.0)
    else:
        kinked(float(sys.argv[2]), float(sys.argv[3]), [float(x) for x in sys.argv[4:]])

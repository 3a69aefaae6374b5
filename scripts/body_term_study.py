"""Convergence of the interaction integral's body-force term (serial, small).

    python scripts/body_term_study.py OUTDIR [h ...]      # default h = 0.2 0.1 0.05 0.025

Two gravity-loaded edge cracks: BENCHMARKS 19 (``hydro``: the water-filled crack of
pmm.verify's confined body, gravity along the crack) and the same body with a sideways body
force of gamma / 2 added (``sideways``: a load across the crack, so the term enters K_II and T).
For each: the body-force term -int b . u^aux_,1 q dA against an independent value (the term
integrated by parts: int (b . u^aux) q_,1 dA over the ring, where nothing is singular, by a
400 x 30 polar Gauss rule; exact for a straight crack in a homogeneous disc inside the body)
for the old rule (wedges at the tip, constrained Delaunay, degree 5 per triangle, each triangle
split into 4^k for k = 0, 1, 2) and the tip-centred rule (pmm.fracture.sif._fan_quadrature,
edge_gauss = 2 to 8); then K_I, K_II, T with either rule over h and over ring radii.
Prints tables and writes body_term_quadrature.png and body_term_K_T.png to OUTDIR.
"""

from __future__ import annotations

import dataclasses
import sys
from pathlib import Path

import numpy as np
import shapely

from pmm.fracture import sif
from pmm.fracture.tips import find_tips, sif_radius
from pmm.verify import builders as B, exact
from pmm.verify.solve import solve

WEDGES = 16


def old_rule_points(disc, pieces, tip, r_out, split: int = 0):
    """The rule this study replaced: the disc cut into WEDGES wedges at the tip, each part
    triangulated (constrained Delaunay) with the degree-5 rule, each triangle split into
    4^split."""
    n = 4 * sif.QUAD_SEGS
    ang = np.linspace(0.0, 2 * np.pi, WEDGES + 1)
    rad = r_out / np.cos(np.pi / n)
    wedges = []
    for a0, a1 in zip(ang[:-1], ang[1:]):
        arc = np.linspace(a0, a1, n // WEDGES + 1)
        wedges.append(shapely.Polygon(np.vstack([tip, tip + rad * np.stack([np.cos(arc),
                                                                         np.sin(arc)], 1), tip])))
    polys = sif._piece_polygons(disc, pieces)
    clipped = shapely.intersection(polys[:, None], np.array(wedges, dtype=object)[None, :])
    tris = shapely.constrained_delaunay_triangles(
        shapely.set_precision(clipped.ravel(), sif.SNAP * disc.grid.h))
    parts, idx = shapely.get_parts(tris, return_index=True)
    keep = shapely.get_type_id(parts) == 3
    parts, owner = parts[keep], np.repeat(np.arange(len(pieces)), WEDGES)[idx[keep]]
    xy = shapely.get_coordinates(shapely.get_exterior_ring(parts)).reshape(-1, 4, 2)[:, :3]
    for _ in range(split):                       # midpoint split into 4
        m = 0.5 * (xy + np.roll(xy, -1, axis=1))
        xy = np.concatenate([np.stack([xy[:, 0], m[:, 0], m[:, 2]], 1),
                             np.stack([m[:, 0], xy[:, 1], m[:, 1]], 1),
                             np.stack([m[:, 2], m[:, 1], xy[:, 2]], 1), m])
        owner = np.tile(owner, 4)
    area = 0.5 * np.abs((xy[:, 1, 0] - xy[:, 0, 0]) * (xy[:, 2, 1] - xy[:, 0, 1])
                        - (xy[:, 2, 0] - xy[:, 0, 0]) * (xy[:, 1, 1] - xy[:, 0, 1]))
    pts = np.einsum("qk,tkc->tqc", sif.TRI_POINTS, xy).reshape(-1, 2)
    w = (area[:, None] * sif.TRI_WEIGHTS[None, :]).ravel()
    return pts, w, np.repeat(owner, len(sif.TRI_WEIGHTS)), None


def fan_points(disc, pieces, tip, R, r_in, r_out, edge_gauss):
    polys = sif._piece_polygons(disc, pieces)
    idx = np.flatnonzero(shapely.distance(polys, shapely.Point(tip)) < r_out)
    pts, w, owner, theta = sif._fan_quadrature(polys[idx], tip, R, r_in, r_out,
                                               sif.SNAP * disc.grid.h, None, edge_gauss)
    return pts, w, idx[owner], theta


def body_integral(problem, disc, tip, R, r_in, r_out, rule):
    """The term (3,) from quadrature points (pts, w, owner, theta)."""
    pts, w, owner, theta = rule
    mat = problem.materials[0]
    mu, kappa = mat.young / (2 * (1 + mat.poisson)), sif._kappa(mat.poisson, problem.plane)
    b = np.zeros((len(pts), 2))
    b[:, 1] = -mat.unit_weight
    if problem.body_force is not None:
        b += problem.body_force(pts)
    xl = (pts - tip) @ R.T
    q, _ = sif._weight(xl, r_in, r_out)
    b_l = b @ R.T
    return np.array([-np.sum(w * q * np.einsum("mi,mi->m", b_l, g[:, :, 0]))
                     for _, g, _ in sif._aux_fields(xl, mu, kappa, theta)]), len(pts)


def by_parts(problem, tip, R, r_in, r_out):
    """int_ring (b . u^aux) q_,1 dA (polar Gauss 400 x 30): the term for a straight crack along
    -x1 in a homogeneous disc (the faces have n_1 = 0, q = 0 on the outer circle)."""
    xg, wg = np.polynomial.legendre.leggauss(400)
    xr, wr = np.polynomial.legendre.leggauss(30)
    r = r_in + (r_out - r_in) * 0.5 * (xr + 1)
    TH, RR = np.meshgrid(np.pi * xg, r, indexing="ij")
    W = (np.outer(np.pi * wg, (r_out - r_in) * 0.5 * wr) * RR).ravel()
    xl = np.stack([RR * np.cos(TH), RR * np.sin(TH)], -1).reshape(-1, 2)
    mat = problem.materials[0]
    mu, kappa = mat.young / (2 * (1 + mat.poisson)), sif._kappa(mat.poisson, problem.plane)
    b = np.tile([0.0, -mat.unit_weight], (len(xl), 1))
    if problem.body_force is not None:
        b += problem.body_force(tip + xl @ R)
    b_l = b @ R.T
    dq1 = -xl[:, 0] / (np.hypot(*xl.T) * (r_out - r_in))
    return np.array([np.sum(W * dq1 * np.einsum("mi,mi->m", b_l, u))
                     for u, _, _ in sif._aux_fields(xl, mu, kappa, TH.ravel())])


def case(name: str, h: float):
    p = B.hydro_edge_crack(h)
    if name == "sideways":
        g = 0.5 * B.HYDRO["gamma"]
        p = dataclasses.replace(p, body_force=lambda x: np.tile([g, 0.0], (len(x), 1)))
    return p


def main(out: Path, hs) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    Hy = B.HYDRO
    K_ref = exact.hydro_edge_crack_K(Hy["gamma_w"], Hy["gamma"], Hy["nu"], Hy["a"],
                                     B.HYDRO_BODY_FACTOR)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    rows, default = {}, {}
    for ci, name in enumerate(("hydro", "sideways")):
        for h in hs:
            p = case(name, h)
            s = solve(p)
            (tip,) = find_tips(p)
            pt, R = np.asarray(tip.point, float), sif.tip_frame(tip.direction)
            pieces = np.arange(len(s.disc.pieces))
            E_p = p.materials[0].young / (1 - p.materials[0].poisson ** 2)
            default[h] = sif_radius(p, tip)
            for r_out in sorted({default[h], 0.3, 0.4, 0.6}):
                r_in = sif.R_IN_FRACTION * r_out
                ref = by_parts(p, pt, R, r_in, r_out)
                ii = sif.interaction_integrals(p, s.disc, pieces, s.piece_u, pt, tip.direction,
                                               r_out)
                old, _ = body_integral(p, s.disc, pt, R, r_in, r_out,
                                       old_rule_points(s.disc, pieces, pt, r_out))
                d = old - ii.I_body
                rows[name, h, r_out] = dict(
                    new=(ii.K_I, ii.K_II, ii.T), old=(ii.K_I + 0.5 * E_p * d[0],
                                                      ii.K_II + 0.5 * E_p * d[1],
                                                      ii.T + E_p * d[2]),
                    body_new=ii.I_body, body_old=old, ref=ref)
                print(f"{name} h={h} r_out={r_out:.3f}: body term ref {ref}, old {old}, new "
                      f"{ii.I_body}; K_I {ii.K_I:.6g} (old {rows[name, h, r_out]['old'][0]:.6g}),"
                      f" K_II {ii.K_II:.6g} (old {rows[name, h, r_out]['old'][1]:.6g}), "
                      f"T {ii.T:.6g} (old {rows[name, h, r_out]['old'][2]:.6g})", flush=True)
            if h != hs[len(hs) // 2]:
                continue
            r_out = sif_radius(p, tip)
            r_in = sif.R_IN_FRACTION * r_out
            ref = by_parts(p, pt, R, r_in, r_out)
            scale = np.max(np.abs(ref))
            ax = axes[ci]
            for label, rules, mk in (
                    ("old rule, triangles split 4^k, k = 0, 1, 2",
                     [old_rule_points(s.disc, pieces, pt, r_out, k) for k in range(3)], "o-"),
                    ("tip-centred rule, edge_gauss 2 ... 8",
                     [fan_points(s.disc, pieces, pt, R, r_in, r_out, n) for n in range(2, 9)],
                     "s-")):
                vals = [body_integral(p, s.disc, pt, R, r_in, r_out, rl) for rl in rules]
                npts = [n for _, n in vals]
                for k, (lab, c) in enumerate((("I", "C0"), ("II", "C1"), ("point force", "C2"))):
                    err = [max(abs(v[k] - ref[k]) / scale, 1e-17) for v, _ in vals]
                    print(f"  {name} {label} {lab}: points {npts} |error| / max|term| {err}")
                    ax.loglog(npts, err, mk, color=c, label=f"{lab}: {label}")
            ax.set_xlabel("quadrature points")
            ax.set_ylabel("|term - by-parts value| / max |term|")
            ax.set_title(f"{name}, h = {h}, ring {r_out:.2f}")
            ax.legend(fontsize=6)
    fig.tight_layout()
    fig.savefig(out / "body_term_quadrature.png", dpi=110)

    fig, axes = plt.subplots(1, 4, figsize=(18, 4.2))
    for rule, mk in (("old", "o--"), ("new", "s-")):
        K = [rows["hydro", h, default[h]][rule][0] for h in hs]
        axes[0].semilogx(hs, np.array(K) / K_ref - 1, mk, label=f"hydro, {rule} rule")
        for name, c in (("hydro", "C0"), ("sideways", "C1")):
            if name == "sideways":
                axes[1].semilogx(hs, [rows[name, h, 0.4][rule][1] for h in hs], mk, color=c,
                                 label=f"{name}, {rule} rule")
            axes[2].semilogx(hs, [rows[name, h, 0.4][rule][2] for h in hs], mk, color=c,
                             label=f"{name}, {rule} rule")
            radii = sorted(r for (n, hh, r) in rows if n == name and hh == hs[-1])
            axes[3].plot(radii, [rows[name, hs[-1], r][rule][2] for r in radii], mk, color=c,
                         label=f"{name}, {rule} rule")
    axes[0].set_xlabel("h (m)")
    axes[0].set_ylabel("K_I / reference - 1 (hydro, the verify ring)")
    axes[1].set_xlabel("h (m)")
    axes[1].set_ylabel("K_II (Pa m^0.5), ring 0.4 m")
    axes[2].set_xlabel("h (m)")
    axes[2].set_ylabel("T (Pa), ring 0.4 m")
    axes[3].set_xlabel(f"ring radius (m), h = {hs[-1]}")
    axes[3].set_ylabel("T (Pa)")
    for ax in axes:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "body_term_K_T.png", dpi=110)


if __name__ == "__main__":
    main(Path(sys.argv[1]), [float(x) for x in sys.argv[2:]] or [0.2, 0.1, 0.05, 0.025])

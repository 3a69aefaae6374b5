"""Stress intensity factors by the domain form of the interaction integral (numpy and shapely).

Yau, Wang & Corten (1980); the XFEM form of Moes, Dolbow & Belytschko (1999). In crack-tip
coordinates (x1 along the crack's direction at the tip, x2 to its left) the interaction integral
of the computed field (sigma, eps, u) with an auxiliary Williams field (aux) is

    I = int_A [sigma_ij u^aux_i,1 + sigma^aux_ij u_i,1 - sigma^aux_ij eps_ij delta_1j] q,j dA
        - int_faces t . u^aux_,1 q ds - int_A b . u^aux_,1 q dA,

and K = E' I / 2 with the mode I (K_I) or mode II (K_II) auxiliary field of unit intensity;
E' = E (plane stress) or E / (1 - nu^2) (plane strain). The second term carries the tractions t
on both crack faces: the pressure, -p m (m the outward normal of the material at the face), and
the contact springs of a converged open-close state; the auxiliary fields are traction free on
the faces, so only the computed tractions enter. The third is the body force b (gravity): the
domain form assumes div sigma = 0 otherwise. With the field of a unit point force at the tip
(Kfouri 1986) as the auxiliary field, E' I = sigma_11 - sigma_22 of the constant stress at the
tip, which gives the T-stress (sigma_22 there is the faces' normal stress).

Weight q (the "plateau"): q = 1 for r < r_in = radius / 2, falling linearly to 0 at
r_out = radius. q,j vanishes outside the annulus, so only pieces in the annulus contribute and the
tip triangle (whose field is not singular) should lie inside r_in: take radius >= about 3 h
(``tips.sif_radius`` chooses it).

A kinked crack (a grown path): the auxiliary fields' branch cut follows the crack behind the
tip (``CrackBranch``), so they are smooth in the material, and the faces behind the last kink,
which are not along x1, carry the whole face term -int (t . u^aux_,1 + t^aux . u_,1 -
W^int m_1) q ds (t^aux = sigma^aux m, W^int = sigma^aux : eps, m the material's outward
normal), with the computed field of the piece on each side. On the last segment t^aux and m_1
vanish. The domain form has no terms for a body boundary or another crack inside the ring:
keep the ring off them.

Quadrature: every piece (whole triangle or cut polygon) is clipped by the annulus (a polygon
that contains the exact annulus, q,j set to zero outside it), so the integrand is smooth on each
part; the parts are triangulated (constrained Delaunay) and integrated with a 7-point
degree-5 rule. The body-force term, singular at the tip (r^-1/2 for K, r^-1 for T), takes a
tip-centred rule instead (``_fan_quadrature``): each piece as the signed sum of the triangles
from the tip to its edges, in Duffy coordinates split at r_in and r_out, exact for a constant
body force (the rule of wedges and Delaunay triangles it replaced was 1e-3 off in K's term and
gave T a term where the exact one is 0). The face term is integrated along the crack polyline (the physical faces, up to
the tip) with Gauss-Legendre in s = sqrt(arc length from the tip), which removes the 1/sqrt(r)
singularity of u^aux_,1. The J-integral of the computed field (with its own face term on the
discretization's face edges) is returned as a check: J = (K_I^2 + K_II^2) / E'.

Pieces that are not passed in are left out: pass every piece of the annulus (in parallel,
gather them first).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from ..fem.elasticity import piece_strain
from .faces import crack_contact_tractions, face_pressure, left_normals

#: Dunavant degree-5 rule: barycentric points (7, 3), weights (7,) summing to 1
_A1, _B1 = 0.059715871789770, 0.470142064105115
_A2, _B2 = 0.797426985353087, 0.101286507323456
TRI_POINTS = np.array([[1 / 3, 1 / 3, 1 / 3],
                       [_A1, _B1, _B1], [_B1, _A1, _B1], [_B1, _B1, _A1],
                       [_A2, _B2, _B2], [_B2, _A2, _B2], [_B2, _B2, _A2]])
TRI_WEIGHTS = np.array([0.225] + [0.132394152788506] * 3 + [0.125939180544827] * 3)
#: Gauss-Legendre points per interval of the face integral
FACE_GAUSS = 8
#: segments per quarter circle of the annulus polygons
QUAD_SEGS = 32
#: inner radius of the plateau relative to the outer radius
R_IN_FRACTION = 0.5
#: the quadrature's polygons are snapped to a grid of this fraction of h before they are
#: triangulated (_triangle_quadrature)
SNAP = 1e-9
#: Gauss points along each stretch of an edge and along each stretch of a ray of the body-force
#: term's tip-centred quadrature (_fan_quadrature)
FAN_EDGE_GAUSS = 8
FAN_RAY_GAUSS = 3
#: the longest stretch of an edge in the sinh variable of _fan_quadrature
FAN_SINH_STEP = 1.0


@dataclass(frozen=True)
class TipIntegrals:
    K_I: float
    K_II: float
    J: float                  # J-integral of the computed field (domain + face terms)
    E_prime: float
    r_in: float
    r_out: float
    I_domain: np.ndarray      # (3,) domain part of the interaction integrals (I, II, point force)
    I_faces: np.ndarray       # (3,) crack-face traction part (pressure, water, contact springs)
    T: float = 0.0            # T-stress: the constant sigma_11 ahead of the tip
    I_body: np.ndarray | None = None   # (3,) body-force part
    face_sigma_22: float = 0.0         # normal stress the faces impose at the tip (-p - contact)
    face_sigma_12: float = 0.0         # shear stress the faces impose at the tip (contact)

    @property
    def J_from_K(self) -> float:
        return (self.K_I**2 + self.K_II**2) / self.E_prime


def _kappa(nu: float, plane: str) -> float:
    return 3.0 - 4.0 * nu if plane == "strain" else (3.0 - nu) / (1.0 + nu)


def williams_fields(xl: np.ndarray, mode: int, mu: float, kappa: float,
                    theta: np.ndarray | None = None):
    """Unit-K Williams field of mode 1 or 2 at local points xl (m, 2).

    Returns (u (m, 2), grad u (m, 2, 2) with [i, j] = u_i,j, stress (m, 2, 2)), all in crack-tip
    coordinates. ``theta`` overrides atan2(x2, x1) (to pick the side of the crack on its faces).
    """
    r = np.hypot(xl[:, 0], xl[:, 1])
    th = np.arctan2(xl[:, 1], xl[:, 0]) if theta is None else np.asarray(theta, float)
    s, c = np.sin(0.5 * th), np.cos(0.5 * th)
    s3, c3 = np.sin(1.5 * th), np.cos(1.5 * th)
    st, ct = np.sin(th), np.cos(th)
    if mode == 1:
        f = np.stack([c * (kappa - 1 + 2 * s**2), s * (kappa + 1 - 2 * c**2)], -1)
        df = np.stack([-0.5 * s * (kappa - 1 + 2 * s**2) + c * st,
                       0.5 * c * (kappa + 1 - 2 * c**2) + s * st], -1)
        s11 = c * (1 - s * s3)
        s22 = c * (1 + s * s3)
        s12 = s * c * c3
    elif mode == 2:
        f = np.stack([s * (kappa + 1 + 2 * c**2), -c * (kappa - 1 - 2 * s**2)], -1)
        df = np.stack([0.5 * c * (kappa + 1 + 2 * c**2) - s * st,
                       0.5 * s * (kappa - 1 - 2 * s**2) + c * st], -1)
        s11 = -s * (2 + c * c3)
        s22 = s * c * c3
        s12 = c * (1 - s * s3)
    else:
        raise ValueError(f"mode must be 1 or 2, not {mode}")
    sq = np.sqrt(2 * np.pi * r)
    u = (np.sqrt(r / (2 * np.pi)) / (2 * mu))[:, None] * f
    amp = (1.0 / (2 * mu * sq))[:, None]
    grad = np.stack([amp * (0.5 * ct[:, None] * f - st[:, None] * df),     # d/dx1
                     amp * (0.5 * st[:, None] * f + ct[:, None] * df)], -1)  # d/dx2
    stress = np.stack([np.stack([s11, s12], -1), np.stack([s12, s22], -1)], -2) / sq[:, None, None]
    return u, grad, stress


def tip_frame(direction) -> np.ndarray:
    """Rotation R (2, 2) whose rows are the local axes e1 (the crack direction) and e2."""
    d = np.asarray(direction, float)
    if d.ndim == 0:
        d = np.array([np.cos(d), np.sin(d)])
    d = d / np.linalg.norm(d)
    return np.array([[d[0], d[1]], [-d[1], d[0]]])


class CrackBranch:
    """The branch cut of the auxiliary fields along the crack behind the tip.

    The Williams and point-force fields are analytic in z^(1/2) and log z; their cut must lie
    on the crack, or they jump inside the material and the domain form picks up a line integral
    that nobody adds. Behind a kink the crack leaves the ray theta = pi: here theta is the angle
    continued from the ahead direction without crossing the crack polyline (tip coordinates,
    ``local`` ordered from the tip, first point 0). This needs the crack to run away from the
    tip (its distance from the tip growing along it) out to the ring: ``reach`` is how far it
    does. No polyline: the straight cut theta in (-pi, pi]."""

    def __init__(self, local: np.ndarray | None = None):
        if local is None or len(local) < 2:
            self.r, self.phi, self.points, self.reach = np.zeros(1), np.array([np.pi]), None, np.inf
            return
        local = np.asarray(local, float)
        d = np.diff(local, axis=0)
        L = np.linalg.norm(d, axis=1)
        r = np.hypot(local[:, 0], local[:, 1])
        # a segment along which the distance from the tip falls somewhere (it starts towards
        # the tip) ends the part the cut can follow by radius
        away = np.einsum("sk,sk->s", local[:-1], d) >= -1e-12 * L * np.maximum(r[:-1], L)
        away &= L > 0
        n = int(np.argmin(away)) if not away.all() else len(d)
        self.points = local[:n + 1]
        self.r = r[:n + 1]
        ang = np.arctan2(local[:n + 1, 1], local[:n + 1, 0])
        phi = np.full(n + 1, np.pi)
        for k in range(1, n + 1):        # the vertices' angles, unwrapped along the crack
            phi[k] = phi[k - 1] + _wrap(ang[k] - phi[k - 1])
        self.phi = phi
        self.reach = float(self.r[-1])

    def crack_angle(self, r: np.ndarray) -> np.ndarray:
        """The (continued) angle of the crack's point at distance r from the tip (m,)."""
        r = np.asarray(r, float)
        if self.points is None or len(self.r) < 2:
            return np.full(r.shape, self.phi[-1])
        k = np.clip(np.searchsorted(self.r, r, side="right") - 1, 0, len(self.r) - 2)
        a, b = self.points[k], self.points[k + 1]
        d = b - a
        dd = np.einsum("mk,mk->m", d, d)
        ad = np.einsum("mk,mk->m", a, d)
        aa = np.einsum("mk,mk->m", a, a)
        t = (-ad + np.sqrt(np.maximum(ad * ad - dd * (aa - r * r), 0.0))) / dd
        p = a + np.clip(t, 0.0, 1.0)[:, None] * d
        phi = self.phi[k] + _wrap(np.arctan2(p[:, 1], p[:, 0]) - self.phi[k])
        return np.where(r >= self.r[-1], self.phi[-1], phi)

    def theta(self, xl: np.ndarray) -> np.ndarray:
        """The angle of local points xl (m, 2) in (phi - 2 pi, phi], phi the crack's angle at
        their radius: continuous across theta = pi off the crack, jumping across the crack."""
        a = np.arctan2(xl[:, 1], xl[:, 0])
        if self.points is None:
            return a
        phi = self.crack_angle(np.hypot(xl[:, 0], xl[:, 1]))
        return phi - np.mod(phi - a, 2.0 * np.pi)


def _wrap(a):
    """Angles brought into [-pi, pi)."""
    return np.mod(np.asarray(a, float) + np.pi, 2.0 * np.pi) - np.pi


def _weight(xl: np.ndarray, r_in: float, r_out: float):
    """q (m,) and its gradient (m, 2) at local points."""
    r = np.hypot(xl[:, 0], xl[:, 1])
    q = np.clip((r_out - r) / (r_out - r_in), 0.0, 1.0)
    ring = (r > r_in) & (r < r_out)
    dq = np.where(ring[:, None], -xl / (np.maximum(r, 1e-300)[:, None] * (r_out - r_in)), 0.0)
    return q, dq


def _piece_polygons(disc, pieces: np.ndarray) -> np.ndarray:
    geoms = disc.pieces.geoms[pieces].copy()
    whole = np.array([g is None for g in geoms], dtype=bool)
    if whole.any():
        xy = disc.grid.triangle_xy(disc.pieces.tri[pieces[whole]])
        geoms[whole] = shapely.polygons(np.concatenate([xy, xy[:, :1]], axis=1))
    return geoms


def _ring_quadrature(disc, pieces: np.ndarray, tip: np.ndarray, r_in: float, r_out: float):
    """Quadrature points (k, 2), weights (k,) and the position in ``pieces`` of each point."""
    n = 4 * QUAD_SEGS
    outer = shapely.Point(tip).buffer(r_out / np.cos(np.pi / n), quad_segs=QUAD_SEGS)
    inner = shapely.Point(tip).buffer(r_in, quad_segs=QUAD_SEGS)
    annulus = shapely.difference(outer, inner)
    clipped = shapely.intersection(_piece_polygons(disc, pieces), annulus)
    return _triangle_quadrature(clipped, np.arange(len(pieces)), SNAP * disc.grid.h)


def _triangle_quadrature(clipped: np.ndarray, owner: np.ndarray, grid: float):
    """Degree-5 quadrature over polygons ``clipped`` (each owned by ``owner``, a position in the
    pieces), triangulated (constrained Delaunay) once snapped to ``grid`` (m): points (k, 2),
    weights (k,), owners (k,). A convex part with co-circular vertices (an isosceles
    trapezoid, common where a wedge's ray crosses the regular grid) has two Delaunay
    triangulations, and the round-off of its coordinates picked one: paths 3e-13 m apart on 1
    and 2 ranks took different diagonals, which moved K_II by 3e-7 of itself (the integrand is
    near-singular). Snapped, the same part gives the same triangles."""
    tris = shapely.constrained_delaunay_triangles(shapely.set_precision(clipped, grid))
    parts, idx = shapely.get_parts(tris, return_index=True)
    keep = shapely.get_type_id(parts) == 3
    parts, owner = parts[keep], owner[idx[keep]]
    if len(parts) == 0:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64)
    xy = shapely.get_coordinates(shapely.get_exterior_ring(parts)).reshape(len(parts), 4, 2)[:, :3]
    area = 0.5 * np.abs((xy[:, 1, 0] - xy[:, 0, 0]) * (xy[:, 2, 1] - xy[:, 0, 1])
                        - (xy[:, 2, 0] - xy[:, 0, 0]) * (xy[:, 1, 1] - xy[:, 0, 1]))
    pts = np.einsum("qk,tkc->tqc", TRI_POINTS, xy).reshape(-1, 2)
    w = (area[:, None] * TRI_WEIGHTS[None, :]).ravel()
    return pts, w, np.repeat(owner, len(TRI_WEIGHTS))


def _crack_of_tip(problem, tip: np.ndarray, tol: float):
    """(crack index, its points ordered from the tip) of the crack that ends at ``tip``, or None."""
    best, dist = None, tol
    for k, c in enumerate(problem.cracks):
        pts = np.asarray(c.points, float)
        for end, ordered in ((pts[0], pts), (pts[-1], pts[::-1])):
            d = float(np.hypot(*(end - tip)))
            if d <= dist:
                best, dist = (k, ordered), d
    return best


def point_force_fields(xl: np.ndarray, mu: float, kappa: float, theta: np.ndarray | None = None):
    """Field of a unit point force along x1 at the tip of a semi-infinite crack (Kfouri 1986).

    The auxiliary field of the T-stress: sigma_11 = -cos^3(t) / (pi r), sigma_22 =
    -cos(t) sin^2(t) / (pi r), sigma_12 = -cos^2(t) sin(t) / (pi r); traction free on the faces.
    Returns (u, grad u, stress) like ``williams_fields`` (u up to a rigid motion)."""
    r = np.hypot(xl[:, 0], xl[:, 1])
    th = np.arctan2(xl[:, 1], xl[:, 0]) if theta is None else np.asarray(theta, float)
    s, c = np.sin(th), np.cos(th)
    a, b, e = (1 + kappa) / (8 * np.pi * mu), (kappa - 1) / (8 * np.pi * mu), 1 / (4 * np.pi * mu)
    u = np.stack([-a * np.log(r) - e * s * s, -b * th + e * s * c], -1)
    # d/dx1 = c d/dr - (s/r) d/dt, d/dx2 = s d/dr + (c/r) d/dt
    du1_dr, du1_dt = -a / r, -2 * e * s * c
    du2_dr, du2_dt = 0.0 * r, -b + e * np.cos(2 * th)
    grad = np.stack([np.stack([c * du1_dr - s / r * du1_dt, s * du1_dr + c / r * du1_dt], -1),
                     np.stack([c * du2_dr - s / r * du2_dt, s * du2_dr + c / r * du2_dt], -1)], -2)
    amp = -1.0 / (np.pi * r)
    s11, s22, s12 = amp * c**3, amp * c * s * s, amp * c * c * s
    stress = np.stack([np.stack([s11, s12], -1), np.stack([s12, s22], -1)], -2)
    return u, grad, stress


def _theta(branch, xl):
    return None if branch is None else branch.theta(xl)


def _aux_fields(xl, mu, kappa, theta=None):
    """The three auxiliary fields (mode I, mode II, point force): list of (u, grad, stress)."""
    return [williams_fields(xl, 1, mu, kappa, theta), williams_fields(xl, 2, mu, kappa, theta),
            point_force_fields(xl, mu, kappa, theta)]


def _face_quadrature(problem, ordered: np.ndarray, crack: int, tip, r_in, r_out):
    """Points (k, 2), weights (k,) and segment index along the crack from the tip out to r_out,
    in s = sqrt(distance) on the tip's segment (u^aux_,1 ~ 1/sqrt(r) there)."""
    x_gl, w_gl = np.polynomial.legendre.leggauss(FACE_GAUSS)
    xs, ws, segs = [], [], []
    for k, (a, b) in enumerate(zip(ordered[:-1], ordered[1:])):
        L = float(np.hypot(*(b - a)))
        if L == 0.0 or min(np.hypot(*(a - tip)), np.hypot(*(b - tip))) > r_out + L:
            continue
        d = (b - a) / L
        t_break = [0.0, L]
        rel = a - tip
        for rad in (r_in, r_out):                 # |rel + t d| = rad
            bq, cq = 2 * rel @ d, rel @ rel - rad**2
            disc_ = bq * bq - 4 * cq
            if disc_ > 0:
                t_break += [(-bq - np.sqrt(disc_)) / 2, (-bq + np.sqrt(disc_)) / 2]
        lvl = problem.water_level
        if problem.cracks[crack].water and lvl is not None and d[1] != 0:
            t_break.append((lvl - a[1]) / d[1])
        tb = np.unique(np.clip(t_break, 0.0, L))
        first = k == 0
        for t0, t1 in zip(tb[:-1], tb[1:]):
            if first:
                s0, s1 = np.sqrt(t0), np.sqrt(t1)
                s = 0.5 * (s0 + s1) + 0.5 * (s1 - s0) * x_gl
                t, w = s * s, 0.5 * (s1 - s0) * w_gl * 2 * s
            else:
                t, w = 0.5 * (t0 + t1) + 0.5 * (t1 - t0) * x_gl, 0.5 * (t1 - t0) * w_gl
            xs.append(a + t[:, None] * d)
            ws.append(w)
            segs.append(np.full(len(t), k))
    if not xs:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64)
    return np.concatenate(xs), np.concatenate(ws), np.concatenate(segs)


def _face_aux_term(problem, ordered: np.ndarray, crack: int, tip, R, r_in, r_out, mu, kappa,
                   springs=None, branch: CrackBranch | None = None, field=None) -> np.ndarray:
    """-int_faces (t . u^aux_,1 + t^aux . u_,1 - W^int m_1) q ds over both faces for the three
    auxiliary fields (3,), m the material's outward normal, W^int = sigma^aux : eps.

    t: the traction on each face, -p m from the pressure plus the contact springs
    (``springs``: a ContactTractions of this crack, or None). The point-force field takes the
    normal tractions only: a shear traction on the faces adds a log(r) term to sigma_11, and T
    is not defined there. On the tip's last segment (along -x1) t^aux = 0 and m_1 = 0; behind
    its last kink neither is, and the computed field enters: ``field`` (points (m, 2) ->
    (grad u (m, 2, 2), strain (m, 2, 2)) in tip coordinates, NaN where no material is) gives
    it on each side; ``branch`` puts the auxiliary fields' cut on the crack."""
    x, w, seg = _face_quadrature(problem, ordered, crack, tip, r_in, r_out)
    out = np.zeros(3)
    if len(x) == 0:
        return out
    branch = branch if branch is not None else CrackBranch()
    d = ordered[seg + 1] - ordered[seg]
    d /= np.linalg.norm(d, axis=1)[:, None]
    nrm = np.stack([-d[:, 1], d[:, 0]], 1)
    xl = (x - tip) @ R.T
    q, _ = _weight(xl, r_in, r_out)
    p = face_pressure(problem, crack, x)
    r = np.hypot(xl[:, 0], xl[:, 1])
    behind = seg > 0                          # behind the last kink
    if springs is not None:
        line = shapely.LineString(np.asarray(problem.cracks[crack].points, float))
        s = shapely.line_locate_point(line, shapely.points(x))
        t_left = springs.at(s)
        left = left_normals(np.asarray(problem.cracks[crack].points, float), s)
    for side in (1.0, -1.0):                  # material on the side +side * nrm
        m = -side * nrm                       # its outward normal
        t = -p[:, None] * m
        if springs is not None:
            on_left = np.einsum("mk,mk->m", side * nrm, left) > 0
            t = t + np.where(on_left[:, None], t_left, -t_left)
        t_l, m_l = t @ R.T, m @ R.T
        t_n = np.einsum("mk,mk->m", t_l, m_l)[:, None] * m_l
        off = xl + 1e-7 * r[:, None] * (-m_l)
        theta = branch.theta(off)
        aux = _aux_fields(xl, mu, kappa, theta)
        for k, (_, grad, _) in enumerate(aux):
            tk = t_n if k == 2 else t_l
            out[k] -= np.sum(w * q * np.einsum("mi,mi->m", tk, grad[:, :, 0]))
        if field is None or not np.any(behind):
            continue
        b = np.flatnonzero(behind)
        h = problem.h
        g, e = field(x[b] + side * 1e-6 * h * nrm[b])   # a hair into the material
        ok = np.isfinite(g[:, 0, 0])
        for k, (_, _, sa) in enumerate(aux):
            sa = sa[b]
            t_aux = np.einsum("mij,mj->mi", sa, m_l[b])
            W = np.einsum("mij,mij->m", sa, e)
            extra = np.einsum("mi,mi->m", t_aux, g[:, :, 0]) - W * m_l[b, 0]
            out[k] -= np.sum(np.where(ok, w[b] * q[b] * extra, 0.0))
    return out


def _fan_quadrature(polys: np.ndarray, tip: np.ndarray, R: np.ndarray, r_in: float,
                    r_out: float, grid: float, branch: CrackBranch | None = None,
                    edge_gauss: int | None = None, ray_gauss: int | None = None):
    """Tip-centred quadrature of f q over the polygons ``polys`` (n,) for integrands f that are
    smooth but for a power r^p (p > -2) of the distance r from the tip, q the plateau weight.

    Each polygon is the signed sum of the triangles (tip, a, b) over its edges a -> b (exterior
    counter-clockwise, holes clockwise). A triangle is mapped from (tau, s) in [0, 1]^2 by
    x = s^2 (a + tau (b - a)) (Duffy, with s = sqrt of the ray's fraction): the Jacobian
    2 s^3 |a x (b - a)| takes r^-1/2 (the Williams fields' gradients) and r^-1 (the point
    force's) to polynomials in s. Each edge is split where it crosses r_in and r_out and each
    ray where it does, so q (1, then linear in r, then 0) is a polynomial on every part too:
    Gauss-Legendre of ``ray_gauss`` points in s is exact for a constant body force, and
    ``edge_gauss`` points in tau converge like those of a smooth integrand. The triangles
    reach outside their polygon: the auxiliary fields are continued there from the polygon
    (the angle continued from a point of the polygon, not the crack's branch), so a polygon
    that does not straddle the crack needs no cut at the tip.

    Returns points (k, 2) (global), signed weights (k,), the polygon of each (k,) and the
    continued angle of each in tip coordinates (k,)."""
    n_t = FAN_EDGE_GAUSS if edge_gauss is None else edge_gauss
    n_s = FAN_RAY_GAUSS if ray_gauss is None else ray_gauss
    empty = (np.zeros((0, 2)), np.zeros(0), np.zeros(0, np.int64), np.zeros(0))
    polys = shapely.set_precision(np.asarray(polys, dtype=object), grid)
    centre = shapely.get_coordinates(shapely.set_precision(shapely.Point(tip), grid))[0]
    parts, owner = shapely.get_parts(polys, return_index=True)
    # a part that holds the tip (a tip inside a whole triangle) or has it on its boundary is
    # cut along x1 at the tip: every part then lies within pi of its angle, and the crack's
    # last segment, where the angle jumps, is on no part's inside
    at_tip = shapely.distance(parts, shapely.Point(centre)) <= grid
    if np.any(at_tip):
        L = 4.0 * max(float(np.max(np.abs(shapely.bounds(parts[at_tip])
                                          - np.tile(centre, 2)))), grid)
        halves = np.array([shapely.Polygon(centre + np.array(c, float) @ R)
                           for c in ([(-L, 0), (L, 0), (L, L), (-L, L)],
                                     [(-L, -L), (L, -L), (L, 0), (-L, 0)])], dtype=object)
        cut = shapely.intersection(parts[at_tip][:, None], halves[None, :])
        parts = np.concatenate([parts[~at_tip], cut.ravel()])
        owner = np.concatenate([owner[~at_tip], np.repeat(owner[at_tip], 2)])
        parts, k = shapely.get_parts(parts, return_index=True)
        owner = owner[k]
    keep = (shapely.get_type_id(parts) == 3) & ~shapely.is_empty(parts)
    parts, owner = shapely.orient_polygons(parts[keep]), owner[keep]
    if len(parts) == 0:
        return empty
    tip = centre
    # the continued angle: from a point inside each part, within pi of it
    inside = shapely.get_coordinates(shapely.point_on_surface(parts))
    ref_l = (inside - tip) @ R.T
    ref = np.arctan2(ref_l[:, 1], ref_l[:, 0]) if branch is None else branch.theta(ref_l)
    rings, ring_part = shapely.get_rings(parts, return_index=True)
    xy, at = shapely.get_coordinates(rings, return_index=True)
    same = at[:-1] == at[1:]                                 # consecutive vertices of a ring
    a = ((xy[:-1] - tip) @ R.T)[same]
    b = ((xy[1:] - tip) @ R.T)[same]
    edge_part = ring_part[at[:-1][same]]
    d = b - a
    cross = a[:, 0] * d[:, 1] - a[:, 1] * d[:, 0]           # twice the signed triangle area
    # split each edge where |a + t d| = r_in or r_out
    dd = np.einsum("ek,ek->e", d, d)
    ad = np.einsum("ek,ek->e", a, d)
    aa = np.einsum("ek,ek->e", a, a)
    t = [np.zeros(len(a)), np.ones(len(a))]
    for rad in (r_in, r_out):
        disc_ = ad * ad - dd * (aa - rad * rad)
        root = np.sqrt(np.maximum(disc_, 0.0))
        for sgn in (-1.0, 1.0):
            tr = (-ad + sgn * root) / np.maximum(dd, 1e-300)
            t.append(np.where(disc_ > 0, np.clip(tr, 0.0, 1.0), 0.0))
    t = np.sort(np.stack(t, 1), axis=1)
    t0, t1 = t[:, :-1].ravel(), t[:, 1:].ravel()
    e = np.repeat(np.arange(len(a)), t.shape[1] - 1)
    live = (t1 > t0) & (np.abs(cross[e]) > 1e-14 * np.sqrt(aa[e] * dd[e]))
    t0, t1, e = t0[live], t1[live], e[live]
    if len(e) == 0:
        return empty
    # along the edge in sigma: tau = tau0 + (delta / L) sinh(sigma), tau0 the point nearest
    # the tip, delta its distance (Johnston & Elliott's sinh map: the integrand's singularities
    # sit at Im sigma = +-pi/2 however near the edge passes to the tip); stretches of at most
    # FAN_SINH_STEP in sigma, Gauss in each
    L = np.sqrt(dd[e])
    delta = np.abs(cross[e]) / L
    tau0 = -ad[e] / dd[e]
    sig0 = np.arcsinh((t0 - tau0) * L / delta)
    sig1 = np.arcsinh((t1 - tau0) * L / delta)
    n_sub = np.maximum(np.ceil((sig1 - sig0) / FAN_SINH_STEP), 1).astype(np.int64)
    k = np.repeat(np.arange(len(e)), n_sub)
    j = np.arange(len(k)) - np.repeat(np.cumsum(n_sub) - n_sub, n_sub)
    step = (sig1 - sig0)[k] / n_sub[k]
    lo = sig0[k] + j * step
    x_t, w_t = np.polynomial.legendre.leggauss(n_t)
    x_s, w_s = np.polynomial.legendre.leggauss(n_s)
    sig = lo[:, None] + step[:, None] * 0.5 * (x_t + 1)               # (m, n_t)
    tau = tau0[k][:, None] + (delta[k] / L[k])[:, None] * np.sinh(sig)
    wt = (step[:, None] * 0.5 * w_t * (delta[k] / L[k])[:, None] * np.cosh(sig)
          * cross[e[k]][:, None])
    e = e[k]
    end = a[e][:, None, :] + tau[..., None] * d[e][:, None, :]         # (m, n_t, 2)
    rho = np.hypot(end[..., 0], end[..., 1])
    u_in = np.minimum(1.0, r_in / rho)
    u_out = np.minimum(1.0, r_out / rho)
    pts, wts, own = [], [], []
    for u0, u1 in ((np.zeros_like(u_in), u_in), (u_in, u_out)):
        s0, s1 = np.sqrt(u0), np.sqrt(u1)
        s = 0.5 * (s0 + s1)[..., None] + 0.5 * (s1 - s0)[..., None] * x_s   # (m, n_t, n_s)
        w = wt[..., None] * 0.5 * (s1 - s0)[..., None] * w_s * 2 * s**3
        pts.append((s * s)[..., None] * end[:, :, None, :])
        wts.append(w)
        own.append(np.broadcast_to(e[:, None, None], w.shape))
    xl = np.concatenate([p.reshape(-1, 2) for p in pts])
    w = np.concatenate([x.ravel() for x in wts])
    part = edge_part[np.concatenate([x.ravel() for x in own])]
    ok = w != 0.0
    xl, w, part = xl[ok], w[ok], part[ok]
    theta = ref[part] + _wrap(np.arctan2(xl[:, 1], xl[:, 0]) - ref[part])
    return tip + xl @ R, w, owner[part], theta


def _body_term(problem, disc, pieces, tip, R, r_in, r_out, mu, kappa,
               branch: CrackBranch | None = None) -> np.ndarray:
    """-int_A b . u^aux_,1 q dA for the three auxiliary fields (3,): the body force (unit
    weight along -y, and the problem's extra body force) enters the domain form because
    div sigma = -b does not vanish."""
    gamma = np.array([m.unit_weight for m in problem.materials])[disc.material[pieces]]
    if not np.any(gamma) and problem.body_force is None:
        return np.zeros(3)
    polys = _piece_polygons(disc, pieces)
    idx = np.flatnonzero(shapely.distance(polys, shapely.Point(tip)) < r_out)
    pts, w, owner, theta = _fan_quadrature(polys[idx], tip, R, r_in, r_out,
                                           SNAP * disc.grid.h, branch)
    owner = idx[owner]
    b = np.zeros((len(pts), 2))
    b[:, 1] = -gamma[owner]
    if problem.body_force is not None:
        b += np.asarray(problem.body_force(pts), float)
    xl = (pts - tip) @ R.T
    q, _ = _weight(xl, r_in, r_out)
    b_l = b @ R.T
    return np.array([-np.sum(w * q * np.einsum("mi,mi->m", b_l, grad[:, :, 0]))
                     for _, grad, _ in _aux_fields(xl, mu, kappa, theta)])


def interaction_integrals(problem, disc, piece_ids, piece_u, tip, direction,
                          radius: float, contact=None) -> TipIntegrals:
    """K_I, K_II, T (and J) at a crack tip from the pieces ``piece_ids`` with cover values
    ``piece_u``.

    ``direction``: the crack's direction at the tip (pointing ahead of the crack), a vector (2,)
    or an angle in radians counter-clockwise from +x. ``radius``: the outer radius r_out of the
    weight q (r_in = radius / 2). ``contact``: the converged ContactResult, whose spring
    tractions on the crack's faces enter the face term.
    """
    tip = np.asarray(tip, float)
    piece_ids = np.asarray(piece_ids)
    piece_u = np.asarray(piece_u, float)
    R = tip_frame(direction)
    r_out = float(radius)
    r_in = R_IN_FRACTION * r_out
    h = disc.grid.h
    near = np.flatnonzero(np.hypot(*(disc.pieces.centroid[piece_ids] - tip).T) < r_out + 1.5 * h)
    pieces = piece_ids[near]
    u = piece_u[near]

    # material at the tip (assumed homogeneous over the annulus)
    closest = pieces[np.argmin(np.hypot(*(disc.pieces.centroid[pieces] - tip).T))]
    mat = problem.materials[int(disc.material[closest])]
    E, nu = mat.young, mat.poisson
    mu = E / (2 * (1 + nu))
    kappa = _kappa(nu, problem.plane)
    E_prime = E / (1 - nu**2) if problem.plane == "strain" else E

    # computed field per piece in local coordinates: grad u, strain, stress (constant)
    B = piece_strain(disc.grid, disc.pieces.tri[pieces])
    dphi = np.stack([B[:, 0, 0::2], B[:, 1, 1::2]], -1)             # (n, 3, 2) dphi_k/dx_j
    G = np.einsum("nki,nkj->nij", u.reshape(-1, 3, 2), dphi)         # u_i,j global
    Gl = np.einsum("ai,nij,bj->nab", R, G, R)
    D = problem.D()[disc.material[pieces]]
    sv = np.einsum("nij,nj->ni", D, np.einsum("nij,nj->ni", B, u.reshape(-1, 6)))
    S = np.stack([np.stack([sv[:, 0], sv[:, 2]], -1), np.stack([sv[:, 2], sv[:, 1]], -1)], -2)
    Sl = np.einsum("ai,nij,bj->nab", R, S, R)
    El = 0.5 * (Gl + np.transpose(Gl, (0, 2, 1)))

    # the crack that ends here: its faces' tractions, and the auxiliary fields' cut along it
    found = _crack_of_tip(problem, tip, 1e-6 * max(h, r_out))
    branch = (CrackBranch((found[1] - tip) @ R.T) if found is not None else None)

    # domain terms at the quadrature points of the annulus
    pts, w, owner = _ring_quadrature(disc, pieces, tip, r_in, r_out)
    xl = (pts - tip) @ R.T
    _, dq = _weight(xl, r_in, r_out)
    s, g, e = Sl[owner], Gl[owner], El[owner]
    I_dom = np.zeros(3)
    for k, (_, ga, sa) in enumerate(_aux_fields(xl, mu, kappa, _theta(branch, xl))):
        integrand = (np.einsum("pij,pi,pj->p", s, ga[:, :, 0], dq)
                     + np.einsum("pij,pi,pj->p", sa, g[:, :, 0], dq)
                     - np.einsum("pij,pij->p", sa, e) * dq[:, 0])
        I_dom[k] = np.sum(w * integrand)
    J_dom = np.sum(w * (np.einsum("pij,pi,pj->p", s, g[:, :, 0], dq)
                        - 0.5 * np.einsum("pij,pij->p", s, e) * dq[:, 0]))
    I_body = _body_term(problem, disc, pieces, tip, R, r_in, r_out, mu, kappa, branch)

    # crack-face tractions
    I_face = np.zeros(3)
    J_face = 0.0
    face_normal = face_shear = 0.0
    if found is not None:
        k, ordered = found
        springs = crack_contact_tractions(problem, contact, k) if contact is not None else None
        field = _side_field(disc, pieces, Gl, El)
        I_face = _face_aux_term(problem, ordered, k, tip, R, r_in, r_out, mu, kappa, springs,
                                branch, field)
        J_face = _face_fe_term(problem, disc, k, pieces, Gl, El, Sl, tip, R, r_in, r_out)
        face_normal, face_shear = _tip_face_traction(problem, ordered, k, R, springs)
    I = I_dom + I_face + I_body
    K = 0.5 * E_prime * I[:2]
    # the point-force integral gives E' I = sigma_11 - sigma_22 of the constant stress at the
    # tip; sigma_22 there is the normal stress the faces impose (-p, less any contact)
    T = E_prime * I[2] + face_normal
    return TipIntegrals(float(K[0]), float(K[1]), float(J_dom + J_face), float(E_prime),
                        r_in, r_out, I_dom, I_face, float(T), I_body, float(face_normal),
                        float(face_shear))


def _side_field(disc, pieces: np.ndarray, Gl: np.ndarray, El: np.ndarray):
    """points (m, 2) -> (grad u, strain) (m, 2, 2) in tip coordinates of the piece (of
    ``pieces``) holding each point; NaN where none does."""
    tree = shapely.STRtree(_piece_polygons(disc, pieces))

    def field(xy: np.ndarray):
        g = np.full((len(xy), 2, 2), np.nan)
        e = np.full((len(xy), 2, 2), np.nan)
        if len(xy):
            at, piece = tree.query(shapely.points(xy), predicate="within")
            g[at], e[at] = Gl[piece], El[piece]
        return g, e
    return field


def _tip_face_traction(problem, ordered: np.ndarray, crack: int, R, springs) -> tuple[float, float]:
    """(sigma_22, sigma_12) in tip coordinates that the faces impose at the tip: minus the
    pressure minus the contact compression, and the contact shear."""
    tip = ordered[0]
    sigma_22 = -float(face_pressure(problem, crack, tip[None])[0])
    sigma_12 = 0.0
    if springs is not None and len(springs.s):
        line = shapely.LineString(np.asarray(problem.cracks[crack].points, float))
        s = float(shapely.line_locate_point(line, shapely.Point(tip)))
        t_left = springs.at(np.array([s]))[0]
        left = left_normals(np.asarray(problem.cracks[crack].points, float), np.array([s]))[0]
        t_up = R @ (t_left if left @ R[1] > 0 else -t_left)   # upper face (x2 > 0), m = -e2
        sigma_22 -= float(t_up[1])
        sigma_12 = -float(t_up[0])
    return sigma_22, sigma_12


def _face_fe_term(problem, disc, crack, pieces, Gl, El, Sl, tip, R, r_in, r_out) -> float:
    """-int_faces (t . u_,1 - W m_1) q ds of the computed field (W = sigma : eps / 2, t = -p m)
    over the discretization's face edges: int p (m . u_,1) q ds plus, off the line behind the
    tip (m_1 != 0, behind a kink), int W m_1 q ds."""
    faces = disc.faces
    pos = np.full(len(disc.pieces), -1)
    pos[pieces] = np.arange(len(pieces))
    sel = (disc.face_crack == crack) & (pos[faces.piece] >= 0)
    if not np.any(sel):
        return 0.0
    xy = faces.xy[sel]
    m_local = faces.normal[sel] @ R.T
    L = faces.length[sel]
    at = pos[faces.piece[sel]]
    g1 = Gl[at][:, :, 0]                                             # (e, 2) u_i,1
    W = 0.5 * np.einsum("eij,eij->e", Sl[at], El[at])
    x_gl, w_gl = np.polynomial.legendre.leggauss(FACE_GAUSS)
    total = 0.0
    for t, wt in zip(0.5 * (x_gl + 1), 0.5 * w_gl):
        x = xy[:, 0] + t * (xy[:, 1] - xy[:, 0])
        q, _ = _weight((x - tip) @ R.T, r_in, r_out)
        p = face_pressure(problem, crack, x)
        total += np.sum(wt * L * q * (p * np.einsum("ei,ei->e", m_local, g1) + W * m_local[:, 0]))
    return float(total)


def stress_intensity(problem, disc, piece_ids, piece_u, tip, direction,
                     radius: float, contact=None) -> tuple[float, float]:
    """(K_I, K_II) at a crack tip by the domain interaction integral; see ``interaction_integrals``."""
    res = interaction_integrals(problem, disc, piece_ids, piece_u, tip, direction, radius, contact)
    return res.K_I, res.K_II

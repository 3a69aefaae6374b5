"""The same problems by plain P1 finite elements on body-fitted meshes (scikit-fem, the ``bench``
extra), for the error-against-run-time comparison. Each function takes the element size h and
returns the benchmark's quantity; the time it takes is meshing, assembly and a sparse direct
solve (scipy), as pmm's includes cutting, assembly and MUMPS.
"""

from __future__ import annotations

import numpy as np

from . import builders as B
from . import exact


def available() -> bool:
    try:
        import skfem  # noqa: F401
    except ImportError:
        return False
    return True


def _lame_parameters(E: float, nu: float, plane: str) -> tuple[float, float]:
    lam, mu = E * nu / ((1 + nu) * (1 - 2 * nu)), E / (2 * (1 + nu))
    if plane == "stress":
        lam = 2 * lam * mu / (lam + 2 * mu)
    return lam, mu


def _system(mesh, E: float, nu: float, plane: str):
    from skfem import Basis, ElementTriP1, ElementVector, asm
    from skfem.models.elasticity import linear_elasticity

    basis = Basis(mesh, ElementVector(ElementTriP1()))
    return basis, asm(linear_elasticity(*_lame_parameters(E, nu, plane)), basis)


def _node_dofs(basis, mask: np.ndarray, component: int) -> np.ndarray:
    """Global dofs of one displacement component at the mesh nodes selected by ``mask``."""
    return basis.nodal_dofs[component, np.flatnonzero(mask)]


def _solve(K, f, fixed: np.ndarray, values: np.ndarray) -> np.ndarray:
    from skfem import condense, solve

    x = np.zeros(K.shape[0])
    x[fixed] = values
    return solve(*condense(K, f, x=x, D=fixed))


def _node(mesh, point) -> int:
    return int(np.argmin(np.hypot(mesh.p[0] - point[0], mesh.p[1] - point[1])))


def column_settlement(h: float) -> float:
    from skfem import LinearForm, MeshTri, asm

    C = B.COLUMN
    nx, ny = 2 * max(1, int(np.ceil(C["B"] / (2 * h)))), int(np.ceil(C["H"] / h))
    mesh = MeshTri.init_tensor(np.linspace(0, C["B"], nx + 1), np.linspace(0, C["H"], ny + 1))
    basis, K = _system(mesh, C["E"], C["nu"], "strain")

    @LinearForm
    def gravity(v, w):
        return -C["gamma"] * v.value[1]

    f = asm(gravity, basis)
    x, y = mesh.p
    base, side = np.isclose(y, 0.0), np.isclose(x, 0.0) | np.isclose(x, C["B"])
    fixed = np.unique(np.concatenate([_node_dofs(basis, base, 0), _node_dofs(basis, base, 1),
                                      _node_dofs(basis, side, 0)]))
    u = _solve(K, f, fixed, np.zeros(len(fixed)))
    return float(u[basis.nodal_dofs[1, _node(mesh, (C["B"] / 2, C["H"]))]])


def lame_inner_displacement(h: float) -> float:
    from skfem import FacetBasis, LinearForm, MeshTri, asm

    L = B.LAME
    a, b = L["a"], L["b"]
    nr = max(1, int(np.ceil((b - a) / h)))
    nt = max(1, int(np.ceil(0.25 * np.pi * (a + b) / h)))
    ref = MeshTri.init_tensor(np.linspace(a, b, nr + 1), np.linspace(0, 0.5 * np.pi, nt + 1))
    r, t = ref.p
    mesh = MeshTri(np.stack([r * np.cos(t), r * np.sin(t)]), ref.t)
    basis, K = _system(mesh, L["E"], L["nu"], "strain")
    inner = mesh.facets_satisfying(lambda x: np.hypot(x[0], x[1]) < a + 1e-9 * a)
    fb = FacetBasis(mesh, basis.elem, facets=inner)

    @LinearForm
    def pressure(v, w):
        n = w.n                                   # outward normal of the body
        return -L["p_in"] * (n[0] * v.value[0] + n[1] * v.value[1])

    f = asm(pressure, fb)
    x, y = mesh.p
    fixed = np.unique(np.concatenate([_node_dofs(basis, np.isclose(y, 0.0, atol=1e-12), 1),
                                      _node_dofs(basis, np.isclose(x, 0.0, atol=1e-12), 0)]))
    u = _solve(K, f, fixed, np.zeros(len(fixed)))
    return float(u[basis.nodal_dofs[0, _node(mesh, (a, 0.0))]])


def timoshenko_tip(h: float) -> float:
    from skfem import FacetBasis, LinearForm, MeshTri, asm

    T = B.TIMOSHENKO
    Lb, D = T["L"], T["D"]
    nx, ny = int(np.ceil(Lb / h)), 2 * max(1, int(np.ceil(D / (2 * h))))
    mesh = MeshTri.init_tensor(np.linspace(0, Lb, nx + 1), np.linspace(-D / 2, D / 2, ny + 1))
    basis, K = _system(mesh, T["E"], T["nu"], "stress")
    end = mesh.facets_satisfying(lambda x: np.isclose(x[0], Lb))
    fb = FacetBasis(mesh, basis.elem, facets=end)

    @LinearForm
    def shear(v, w):
        return exact.timoshenko_shear(w.x[1], D, T["P"]) * v.value[1]

    f = asm(shear, fb)
    clamp = np.isclose(mesh.p[0], 0.0)
    ue = exact.timoshenko_displacement(mesh.p[:, clamp].T, Lb, D, T["P"], T["E"], T["nu"], "stress")
    fixed = np.concatenate([_node_dofs(basis, clamp, 0), _node_dofs(basis, clamp, 1)])
    u = _solve(K, f, fixed, np.concatenate([ue[:, 0], ue[:, 1]]))
    return float(u[basis.nodal_dofs[1, _node(mesh, (Lb, 0.0))]])


def griffith_opening(h: float) -> float:
    """Opening at the centre of the pressurized Griffith crack (BENCHMARKS 6) in the plate of
    ``builders.GRIFFITH``: quarter model on a uniform tensor mesh of size h, the crack on
    element edges with its tip at a node (x = a, y = 0), symmetry on both axes (u_y = 0 ahead
    of the tip, u_x = 0 on x = 0), the exact infinite-plate tractions on the outer sides (as
    pmm's plate takes them). Linear elements without a singular tip: the opening's error is
    first order in h."""
    from skfem import FacetBasis, LinearForm, MeshTri, asm

    G = B.GRIFFITH
    E, nu, p, a, w = G["E"], G["nu"], G["p"], G["a"], G["half_width"]
    if abs(a / h - round(a / h)) > 1e-9 or abs(w / h - round(w / h)) > 1e-9:
        raise ValueError(f"h = {h}: a = {a} and the half width {w} must be multiples of h")
    n = int(round(w / h))
    mesh = MeshTri.init_tensor(np.linspace(0.0, w, n + 1), np.linspace(0.0, w, n + 1))
    basis, K = _system(mesh, E, nu, "strain")
    tol = 1e-9 * a
    face = mesh.facets_satisfying(lambda x: (np.abs(x[1]) < tol) & (x[0] < a + tol))
    outer = mesh.facets_satisfying(lambda x: (np.abs(x[0] - w) < tol) | (np.abs(x[1] - w) < tol))

    @LinearForm
    def pressure(v, _):
        return p * v.value[1]                   # t = -p n, n = -y on the face

    @LinearForm
    def remote(v, q):
        xy = np.stack([q.x[0].ravel(), q.x[1].ravel()], -1)
        s = exact.crack_plate_stress(xy, (0.0, 0.0), 0.0, a, (0.0, 0.0, 0.0), p)
        sxx, syy, sxy = (s[:, i].reshape(q.x[0].shape) for i in range(3))
        nx, ny = q.n
        return (sxx * nx + sxy * ny) * v.value[0] + (sxy * nx + syy * ny) * v.value[1]

    f = (asm(pressure, FacetBasis(mesh, basis.elem, facets=face))
         + asm(remote, FacetBasis(mesh, basis.elem, facets=outer, intorder=6)))
    x, y = mesh.p
    fixed = np.unique(np.concatenate([_node_dofs(basis, np.abs(x) < tol, 0),
                                      _node_dofs(basis, (np.abs(y) < tol) & (x > a - tol), 1)]))
    u = _solve(K, f, fixed, np.zeros(len(fixed)))
    return float(2.0 * u[basis.nodal_dofs[1, _node(mesh, (0.0, 0.0))]])


def _graded(length: float, first: float, n: int) -> np.ndarray:
    """n + 1 points from 0 to length, the steps growing geometrically from ``first``."""
    from scipy.optimize import brentq

    if length <= first * n:
        return np.linspace(0.0, length, n + 1)
    q = brentq(lambda q: first * (q**n - 1) / (q - 1) - length, 1.0 + 1e-12, 3.0)
    return np.concatenate([[0.0], np.cumsum(first * q ** np.arange(n))])


def hydro_edge_crack_K(n: int = 300, first: float = 1e-4, B_: float | None = None,
                       H: float | None = None) -> float:
    """K_I of the water-filled edge crack (BENCHMARKS 19, water load alone) in the confined
    B_ x H body of ``builders.HYDRO`` (rollers on both sides, base fixed), crack in the middle.

    Half model (the crack line is a line of symmetry: u_x = 0 below the tip), P1 on a tensor
    mesh graded geometrically to the tip (n steps each way, the first ``first`` a long); K from
    the face opening, K = 2 mu delta sqrt(2 pi / r) / (kappa + 1), its fit in r (quadratic over
    0.02 a < r < 0.2 a) taken at r = 0. The gravity part is the same crack under the face load
    K0 gamma z, so K of the benchmark is this times (gamma_w - K0 gamma) / gamma_w.
    """
    from skfem import FacetBasis, LinearForm, MeshTri, asm

    Hy = B.HYDRO
    E, nu, gw, a = Hy["E"], Hy["nu"], Hy["gamma_w"], Hy["a"]
    half, H = 0.5 * (Hy["B"] if B_ is None else B_), Hy["H"] if H is None else H
    xs = half - _graded(half, first * a, n)[::-1]
    ys = np.concatenate([-a - _graded(H - a, first * a, n)[::-1],
                         (-a + _graded(a, first * a, n))[1:]])
    mesh = MeshTri.init_tensor(xs, ys)
    basis, K = _system(mesh, E, nu, "strain")
    tol = 1e-9 * a
    face = mesh.facets_satisfying(lambda x: (np.abs(x[0] - half) < tol) & (x[1] > -a - tol))

    @LinearForm
    def water(v, w):
        return -gw * np.maximum(-w.x[1], 0.0) * v.value[0]      # t = -p n, n = +x

    f = asm(water, FacetBasis(mesh, basis.elem, facets=face))
    x, y = mesh.p
    on_line = np.abs(x - half) < tol
    fixed = np.unique(np.concatenate([
        _node_dofs(basis, np.abs(x) < tol, 0), _node_dofs(basis, on_line & (y < -a + tol), 0),
        _node_dofs(basis, np.abs(y + H) < tol, 0), _node_dofs(basis, np.abs(y + H) < tol, 1)]))
    u = _solve(K, f, fixed, np.zeros(len(fixed)))
    sel = np.flatnonzero(on_line & (y > -a + tol))
    r = y[sel] + a
    mu, kappa = E / (2 * (1 + nu)), 3 - 4 * nu
    K_apparent = -u[basis.nodal_dofs[0, sel]] * 2 * mu * np.sqrt(2 * np.pi / r) / (kappa + 1)
    fit = (r > 0.02 * a) & (r < 0.2 * a)
    return float(np.polyfit(r[fit], K_apparent[fit], 2)[-1])


def edge_crack_K(n: int = 300, first: float = 1e-4, height: float | None = None,
                 ratio: float | None = None) -> float:
    """K_I of the edge crack in the strip of ``builders.EDGE`` (BENCHMARKS 7: width W, total
    height ``height``, uniform tension s on both ends, ends free), crack depth ratio W.

    Half model (the crack line is a line of symmetry: u_y = 0 ahead of the tip), P1 on a tensor
    mesh graded geometrically to the tip (n steps each way, the first ``first`` W long); K from
    the face opening, K = 2 mu v sqrt(2 pi / r) / (kappa + 1) (v the face's u_y, half the
    opening), its quadratic fit over 0.02 a < r < 0.2 a taken at r = 0.
    """
    from skfem import FacetBasis, LinearForm, MeshTri, asm

    Ed = B.EDGE
    E, nu, s, W = Ed["E"], Ed["nu"], Ed["s"], Ed["W"]
    a = (Ed["ratio"] if ratio is None else ratio) * W
    half = 0.5 * (Ed["height"] if height is None else height)
    xs = np.concatenate([a - _graded(a, first * W, n)[::-1],
                         (a + _graded(W - a, first * W, n))[1:]])
    ys = _graded(half, first * W, n)
    mesh = MeshTri.init_tensor(xs, ys)
    basis, K = _system(mesh, E, nu, "strain")
    tol = 1e-9 * W
    top = mesh.facets_satisfying(lambda x: np.abs(x[1] - half) < tol)

    @LinearForm
    def tension(v, w):
        return s * v.value[1]

    f = asm(tension, FacetBasis(mesh, basis.elem, facets=top))
    x, y = mesh.p
    ahead = (np.abs(y) < tol) & (x > a - tol)
    corner = (np.abs(y) < tol) & (np.abs(x - W) < tol)
    fixed = np.unique(np.concatenate([_node_dofs(basis, ahead, 1), _node_dofs(basis, corner, 0)]))
    u = _solve(K, f, fixed, np.zeros(len(fixed)))
    sel = np.flatnonzero((np.abs(y) < tol) & (x < a - tol))
    r = a - x[sel]
    mu, kappa = E / (2 * (1 + nu)), 3 - 4 * nu
    K_apparent = u[basis.nodal_dofs[1, sel]] * 2 * mu * np.sqrt(2 * np.pi / r) / (kappa + 1)
    fit = (r > 0.02 * a) & (r < 0.2 * a)
    return float(np.polyfit(r[fit], K_apparent[fit], 2)[-1])

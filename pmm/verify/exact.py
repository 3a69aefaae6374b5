"""Closed-form solutions of the reference problems (BENCHMARKS.md), numpy only."""

from __future__ import annotations

import numpy as np


def plane_moduli(E: float, nu: float, plane: str) -> tuple[float, float]:
    """(E', nu') of the plane state: E / (1 - nu^2), nu / (1 - nu) in plane strain."""
    return (E / (1 - nu**2), nu / (1 - nu)) if plane == "strain" else (E, nu)


def constrained_modulus(E: float, nu: float) -> float:
    """M = E (1 - nu) / ((1 + nu)(1 - 2 nu)), the modulus of a laterally confined column."""
    return E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))


def column_settlement(gamma: float, H: float, E: float, nu: float) -> float:
    """Top settlement of the laterally confined gravity column: -gamma H^2 / (2 M) (BENCHMARKS 2)."""
    return -gamma * H**2 / (2 * constrained_modulus(E, nu))


def kirsch_displacement(xy: np.ndarray, a: float, p: float, E: float, nu: float,
                        plane: str = "strain") -> np.ndarray:
    """u (m, 2) around a hole of radius a at the origin under remote tension p along x (Kirsch;
    the form of Sukumar et al. 2001, kappa = 3 - 4 nu in plane strain)."""
    mu = E / (2 * (1 + nu))
    kappa = 3 - 4 * nu if plane == "strain" else (3 - nu) / (1 + nu)
    r = np.hypot(xy[:, 0], xy[:, 1])
    th = np.arctan2(xy[:, 1], xy[:, 0])
    c = p * a / (8 * mu)
    ux = c * (r / a * (kappa + 1) * np.cos(th)
              + 2 * a / r * ((1 + kappa) * np.cos(th) + np.cos(3 * th))
              - 2 * a**3 / r**3 * np.cos(3 * th))
    uy = c * (r / a * (kappa - 3) * np.sin(th)
              + 2 * a / r * ((1 - kappa) * np.sin(th) + np.sin(3 * th))
              - 2 * a**3 / r**3 * np.sin(3 * th))
    return np.stack([ux, uy], -1)


def kirsch_stress(xy: np.ndarray, a: float, p: float) -> np.ndarray:
    """sigma (m, 3) (xx, yy, xy) of the Kirsch solution; sigma_xx(0, a) = 3 p (BENCHMARKS 4)."""
    r = np.hypot(xy[:, 0], xy[:, 1])
    th = np.arctan2(xy[:, 1], xy[:, 0])
    q2, q4 = (a / r) ** 2, (a / r) ** 4
    sxx = 1 - q2 * (1.5 * np.cos(2 * th) + np.cos(4 * th)) + 1.5 * q4 * np.cos(4 * th)
    syy = -q2 * (0.5 * np.cos(2 * th) - np.cos(4 * th)) - 1.5 * q4 * np.cos(4 * th)
    sxy = -q2 * (0.5 * np.sin(2 * th) + np.sin(4 * th)) + 1.5 * q4 * np.sin(4 * th)
    return p * np.stack([sxx, syy, sxy], -1)


def lame_constants(a: float, b: float, p_in: float, p_out: float) -> tuple[float, float]:
    """A, B of sigma_rr = A - B / r^2, sigma_tt = A + B / r^2 (BENCHMARKS 5)."""
    A = (p_in * a**2 - p_out * b**2) / (b**2 - a**2)
    B = (p_in - p_out) * a**2 * b**2 / (b**2 - a**2)
    return A, B


def lame_radial_displacement(r, a: float, b: float, p_in: float, p_out: float, E: float,
                             nu: float) -> np.ndarray:
    """u_r(r) of the thick cylinder in plane strain: (1 + nu) / E [(1 - 2 nu) A r + B / r]."""
    A, B = lame_constants(a, b, p_in, p_out)
    r = np.asarray(r, float)
    return (1 + nu) / E * ((1 - 2 * nu) * A * r + B / r)


def timoshenko_displacement(xy: np.ndarray, L: float, D: float, P: float, E: float,
                            nu: float, plane: str = "stress") -> np.ndarray:
    """u (m, 2) of the cantilever clamped (in the mean) at x = 0 with the parabolic end shear P at
    x = L, y in [-D/2, D/2] (Timoshenko & Goodier; BENCHMARKS 3 at y = 0)."""
    Ep, nup = plane_moduli(E, nu, plane)
    I = D**3 / 12
    x, y = xy[:, 0], xy[:, 1]
    ux = -P * y / (6 * Ep * I) * ((6 * L - 3 * x) * x + (2 + nup) * (y**2 - D**2 / 4))
    uy = P / (6 * Ep * I) * (3 * nup * y**2 * (L - x) + (4 + 5 * nup) * D**2 * x / 4
                             + (3 * L - x) * x**2)
    return np.stack([ux, uy], -1)


def timoshenko_shear(y, D: float, P: float) -> np.ndarray:
    """sigma_xy(y) = P / (2 I) (D^2 / 4 - y^2) of the cantilever (the end traction t_y at x = L)."""
    I = D**3 / 12
    return P / (2 * I) * (D**2 / 4 - np.asarray(y, float) ** 2)


def griffith_K(p: float, a: float) -> float:
    """K_I = p sqrt(pi a) of the pressurized Griffith crack (BENCHMARKS 6)."""
    return p * np.sqrt(np.pi * a)


def griffith_opening(x, p: float, a: float, E: float, nu: float, plane: str = "strain"):
    """Opening 4 p sqrt(a^2 - x^2) / E' of the pressurized Griffith crack (BENCHMARKS 6)."""
    Ep, _ = plane_moduli(E, nu, plane)
    return 4 * p * np.sqrt(a**2 - np.asarray(x, float) ** 2) / Ep


def brown_srawley(r: float) -> float:
    """F(a/W) of the edge crack in a strip under tension, Brown-Srawley (BENCHMARKS 7)."""
    return 1.122 - 0.231 * r + 10.55 * r**2 - 21.71 * r**3 + 30.382 * r**4


def mts_kink(K_I: float, K_II: float) -> float:
    """Kink angle (rad) of the maximum tangential stress criterion (BENCHMARKS 8)."""
    if K_II == 0:
        return 0.0
    return 2 * np.arctan((K_I - np.sqrt(K_I**2 + 8 * K_II**2)) / (4 * K_II))


def hydro_edge_crack_K(gamma_w: float, gamma: float, nu: float, a: float,
                       body_factor: float = 1.0) -> float:
    """K_I = 0.683 (gamma_w - K0 gamma) a sqrt(pi a), K0 = nu / (1 - nu), of the water-filled
    edge crack in a confined body under gravity (BENCHMARKS 19; 0 when the net load closes it).

    0.683 is Tada's half-space factor; ``body_factor`` scales it to a finite confined body (the
    rollers and the fixed base shield the crack: 0.950 for the 10 a x 8 a body of the suite)."""
    net = gamma_w - nu / (1 - nu) * gamma
    return max(0.683 * body_factor * net * a * np.sqrt(np.pi * a), 0.0)


def frictional_slip(tau: float, sigma_n: float, phi_deg: float, cohesion: float, a: float,
                    E: float, nu: float, x: float = 0.0) -> float:
    """Slip of a closed crack (half length a, infinite plate, plane strain) under the shear left
    over by Coulomb friction: 4 (1 - nu^2) (tau - c - mu sigma_n) sqrt(a^2 - x^2) / E
    (BENCHMARKS 12: the crack is a Griffith crack in mode II with that driving stress)."""
    left = max(tau - cohesion - np.tan(np.radians(phi_deg)) * sigma_n, 0.0)
    return 4 * (1 - nu**2) * left * np.sqrt(a**2 - x**2) / E


def westergaard_stress(z: np.ndarray, a: float, s11: float, s22: float, s12: float) -> np.ndarray:
    """sigma (m, 3) (xx, yy, xy) at complex points z around a traction-free crack on [-a, a] of
    the x axis in an infinite plate under remote s11, s22, s12 (Westergaard, modes I and II, plus
    the uniform s11 - s22 along the crack)."""
    z = np.asarray(z, complex)
    sq = np.sqrt(z - a) * np.sqrt(z + a)           # branch cut on the crack only
    dz = 1.0 / sq - z * z / sq**3
    z1, dz1, z2, dz2 = s22 * z / sq, s22 * dz, s12 * z / sq, s12 * dz
    y = z.imag
    sxx = z1.real - y * dz1.imag + (s11 - s22) + 2 * z2.imag + y * dz2.real
    syy = z1.real + y * dz1.imag - y * dz2.real
    sxy = -y * dz1.real + z2.real - y * dz2.imag
    return np.stack([sxx, syy, sxy], -1)


def crack_plate_stress(xy: np.ndarray, centre, beta: float, a: float, remote, pressure: float):
    """sigma (m, 3) in an infinite plate with a straight crack (half length a, centre, angle beta
    from x) under the remote global stress (xx, yy, xy) and a face pressure: the crack-frame
    Westergaard field, plus for the pressure W(p, p, 0) - p I (superposition)."""
    c, s = np.cos(beta), np.sin(beta)
    Q = np.array([[c, s], [-s, c]])                  # rows: the crack's axes
    sx, sy, sxy = remote
    S = Q @ np.array([[sx, sxy], [sxy, sy]]) @ Q.T
    local = (np.asarray(xy, float) - np.asarray(centre, float)) @ Q.T
    z = local[:, 0] + 1j * local[:, 1]
    sl = westergaard_stress(z, a, S[0, 0], S[1, 1], S[0, 1])
    sl += westergaard_stress(z, a, pressure, pressure, 0.0) - pressure * np.array([1.0, 1.0, 0.0])
    T = np.stack([np.stack([sl[:, 0], sl[:, 2]], -1), np.stack([sl[:, 2], sl[:, 1]], -1)], -2)
    G = np.einsum("ia,mab,bj->mij", Q.T, T, Q)
    return np.stack([G[:, 0, 0], G[:, 1, 1], G[:, 0, 1]], -1)



def sampled_kink_exact(centre, beta: float, a: float, remote, pressure: float, r0: float) -> float:
    """Direction (rad, from the crack's direction at its tip centre + a t) of the largest
    sigma_tt on the circle of radius r0 about that tip, in the exact infinite-plate field
    (``crack_plate_stress``): what the sampled-stress criterion estimates, with every term of the
    field (the generalized MTS keeps only K and T, BENCHMARKS 8)."""
    t = np.array([np.cos(beta), np.sin(beta)])
    tip = np.asarray(centre, float) + a * t
    th = np.linspace(-0.5 * np.pi, 0.5 * np.pi, 180_001)
    ang = beta + th
    pts = tip + r0 * np.stack([np.cos(ang), np.sin(ang)], -1)
    s = crack_plate_stress(pts, centre, beta, a, remote, pressure)
    c, sn = np.cos(ang), np.sin(ang)
    s_tt = s[:, 0] * sn * sn + s[:, 1] * c * c - 2.0 * s[:, 2] * sn * c
    return float(th[np.argmax(s_tt)])


def hoek_bray_planar(H: float, psi_f: float, psi_p: float, z: float, z_w: float, c: float,
                     phi: float, gamma: float, gamma_w: float) -> float:
    """FS of planar failure with a water-filled tension crack (Hoek & Bray; BENCHMARKS 14),
    angles in degrees."""
    pp, pf = np.radians(psi_p), np.radians(psi_f)
    A = (H - z) / np.sin(pp)
    W = gamma * H**2 * ((1 - (z / H) ** 2) / np.tan(pp) - 1 / np.tan(pf)) / 2
    U, V = gamma_w * z_w * A / 2, gamma_w * z_w**2 / 2
    return float((c * A + (W * np.cos(pp) - U - V * np.sin(pp)) * np.tan(np.radians(phi)))
                 / (W * np.sin(pp) + V * np.cos(pp)))

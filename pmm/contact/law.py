"""The joint law at contact points: penalty springs with Mohr-Coulomb states (DDA, Shi 1989).

States: OPEN (no springs), STICK (normal spring k_n and shear spring k_s), SLIP (normal spring, and a friction traction
c + sigma_n tan(phi) against the slip, linear in the normal gap so the system stays linear for
fixed states). Water in a crack presses on its faces in every state (effective stress). The
open-close iteration solves with fixed states, updates them from the gaps,
and repeats until no state changes.

Sign conventions: g = u_b - u_a is the jump from face a to face b, g_n = g . n with n from a to
b (g_n < 0 is interpenetration), g_t = g . t; sigma_n = -k_n g_n is the compression carried.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .points import ContactPoints

OPEN, STICK, SLIP = 0, 1, 2
STATE_NAMES = ("open", "stick", "slip")
#: automatic normal penalty: this many times the largest Young's modulus over h, Pa/m
PENALTY_FACTOR = 100.0
#: shear penalty relative to the normal one
SHEAR_RATIO = 0.4


@dataclass(frozen=True)
class JointLaw:
    k_n: float            # Pa/m
    k_s: float            # Pa/m
    tan_phi: float
    cohesion: float       # Pa
    tensile: float        # Pa


def joint_law(young_max: float, h: float, penalty: float, friction_angle: float,
              cohesion: float, tensile_strength: float) -> JointLaw:
    """The law of the scene; penalty 0 means automatic (PENALTY_FACTOR * E_max / h)."""
    k_n = penalty if penalty > 0 else PENALTY_FACTOR * young_max / h
    return JointLaw(k_n, SHEAR_RATIO * k_n, float(np.tan(np.radians(friction_angle))),
                    cohesion, tensile_strength)


def contact_terms(points: ContactPoints, state: np.ndarray, slip_sign: np.ndarray,
                  law: JointLaw, face_pressure: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """K (m, 12, 12) and f (m, 12) of the contact points for fixed states.

    ``face_pressure`` (m,): water (and uniform) pressure in the crack, pushing the faces apart
    whether they touch or not: the springs carry the effective contact stress (Terzaghi).
    """
    Gn, Gt = _normal_tangent_operators(points)
    w = points.weight
    K = holding_stiffness(points, state, law)
    slip = state == SLIP
    # tractions on face b: -k_n g_n n from the normal spring, tau t from friction with
    # tau = -s (c + tan_phi sigma_n) = -s c + s tan_phi k_n g_n; the u-dependent parts go to K
    K -= (w * slip_sign * law.tan_phi * law.k_n * slip)[:, None, None] * Gt[:, :, None] * Gn[:, None, :]
    f = -(w * slip_sign * law.cohesion * slip)[:, None] * Gt
    f += (w * face_pressure)[:, None] * Gn          # water pushes the faces apart, open or not
    return K, f


def _normal_tangent_operators(points: ContactPoints) -> tuple[np.ndarray, np.ndarray]:
    """Gn, Gt (m, 12): g_n = Gn . u and g_t = Gt . u from the pair's covers."""
    G = points.jump_operator()
    return (np.einsum("mak,ma->mk", G, points.normal), np.einsum("mak,ma->mk", G, points.tangent))


def holding_stiffness(points: ContactPoints, state: np.ndarray, law: JointLaw) -> np.ndarray:
    """K (m, 12, 12) of the springs that hold: normal springs of closed points, shear springs of
    sticking ones (a slipping point's shear is fixed by Coulomb: it holds nothing)."""
    Gn, Gt = _normal_tangent_operators(points)
    w = points.weight
    K = (w * law.k_n * (state != OPEN))[:, None, None] * Gn[:, :, None] * Gn[:, None, :]
    K += (w * law.k_s * (state == STICK))[:, None, None] * Gt[:, :, None] * Gt[:, None, :]
    return K


def update_states(points: ContactPoints, state: np.ndarray, slip_sign: np.ndarray,
                  jump: np.ndarray, law: JointLaw) -> tuple[np.ndarray, np.ndarray]:
    """New states and slip directions from the gaps ``jump`` (m, 2) of the last solve."""
    g_n = np.einsum("mk,mk->m", jump, points.normal)
    g_t = np.einsum("mk,mk->m", jump, points.tangent)
    sigma_n = -law.k_n * g_n
    new = state.copy()
    sign = slip_sign.copy()
    limit = law.cohesion + np.maximum(sigma_n, 0.0) * law.tan_phi
    # a closing point sticks if a shear spring could hold it there, else it closes slipping
    # (a frictionless joint always slips: sticking first would pull it open again)
    closing = (state == OPEN) & (g_n < 0)
    closing_slip = closing & (np.abs(law.k_s * g_t) > limit)
    new[closing] = STICK
    new[closing_slip] = SLIP
    sign[closing_slip] = np.sign(g_t[closing_slip])
    closed = state != OPEN
    torn = closed & (sigma_n < -law.tensile)
    new[torn] = OPEN
    stick = (state == STICK) & ~torn
    slips = stick & (np.abs(law.k_s * g_t) > limit)
    new[slips] = SLIP
    sign[slips] = np.sign(g_t[slips])
    # a slip that reverses goes back to stick, unless the joint has no strength to stick
    # with (frictionless and cohesionless there): then it just slides the other way
    reverse = (state == SLIP) & ~torn & (slip_sign * g_t < 0)
    new[reverse & (limit > 0)] = STICK
    free = reverse & (limit <= 0)
    sign[free] = np.sign(g_t[free])
    return new, sign


def law_excess(points: ContactPoints, state: np.ndarray, slip_sign: np.ndarray,
               jump: np.ndarray, law: JointLaw) -> tuple[np.ndarray, float]:
    """How far the solve ``jump`` (m, 2) with fixed states breaks the joint law, per point, as
    a traction (Pa): tension beyond the strength at a closed point, the compression an open
    point's penetration would carry, shear beyond c + sigma_n tan(phi) at a sticking point,
    the shear a slipping point with strength would need to move against its friction; and
    the traction scale to judge it by (the mean compression of the closed points, or the
    strength). All zero: the state is statically admissible."""
    g_n = np.einsum("mk,mk->m", jump, points.normal)
    g_t = np.einsum("mk,mk->m", jump, points.tangent)
    sigma_n = -law.k_n * g_n
    limit = law.cohesion + np.maximum(sigma_n, 0.0) * law.tan_phi
    closed = state != OPEN
    excess = np.where(closed, np.maximum(-sigma_n - law.tensile, 0.0), np.maximum(sigma_n, 0.0))
    excess = np.maximum(excess, np.where(state == STICK, np.abs(law.k_s * g_t) - limit, 0.0))
    backwards = (state == SLIP) & (limit > 0)
    excess = np.maximum(excess, np.where(backwards, -slip_sign * law.k_s * g_t, 0.0))
    w = points.weight * closed
    mean = float(np.sum(w * np.maximum(sigma_n, 0.0)) / np.sum(w)) if np.sum(w) > 0 else 0.0
    return np.maximum(excess, 0.0), max(mean, law.cohesion, law.tensile, np.finfo(float).tiny)


def friction_resists(points: ContactPoints, state: np.ndarray, slip_sign: np.ndarray,
                     motion_jump: np.ndarray) -> bool:
    """True when a free motion (its jumps ``motion_jump`` (m, 2)) meets the most the joints
    can set against it: every slipping point it slides has its friction against that slide,
    and it presses into no open point (which would close and push back). A load that drives
    the motion anyway is more than the joints can hold."""
    slides, presses = _motion_at_points(points, state, motion_jump)
    g_t = np.einsum("mk,mk->m", motion_jump, points.tangent)
    return bool(np.all(slip_sign[slides] * g_t[slides] > 0) and not presses.any())


def _motion_at_points(points: ContactPoints, state: np.ndarray,
                      motion_jump: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The slipping points a motion slides and the open points it presses into (beyond
    round-off of its largest jump)."""
    g_n = np.einsum("mk,mk->m", motion_jump, points.normal)
    g_t = np.einsum("mk,mk->m", motion_jump, points.tangent)
    tol = 1e-6 * max(np.abs(motion_jump).max(initial=0.0), 1e-300)
    return (state == SLIP) & (np.abs(g_t) > tol), (state == OPEN) & (g_n < -tol)


def against_motion(points: ContactPoints, state: np.ndarray, slip_sign: np.ndarray,
                   motion_jump: np.ndarray, law: JointLaw) -> tuple[np.ndarray, np.ndarray]:
    """The states after a solve in which the load drove a free motion (jumps ``motion_jump``)
    that the joints do not meet with all they have: the pinned solve's gaps say nothing of the
    way the body goes, the motion does. An open point it presses into closes (sticking); a
    slipping point it slides against its friction reverses: it sticks, as in
    ``update_states`` (or, with no strength, slides the motion's way)."""
    slides, presses = _motion_at_points(points, state, motion_jump)
    g_t = np.einsum("mk,mk->m", motion_jump, points.tangent)
    reverse = slides & (slip_sign * g_t < 0)
    new, sign = state.copy(), slip_sign.copy()
    new[presses] = STICK
    if law.cohesion > 0 or law.tan_phi > 0:
        new[reverse] = STICK
    else:
        sign[reverse] = np.sign(g_t[reverse])
    return new, sign

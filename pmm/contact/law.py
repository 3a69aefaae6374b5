"""The joint law at contact points: penalty springs with Mohr-Coulomb states (DDA, Shi 1989).

States: OPEN (no springs), STICK (normal spring k_n and shear spring k_s), SLIP (normal spring, and a friction traction
c + sigma_n tan(phi) against the slip, linear in the normal gap so the system stays linear for
fixed states). Water in a crack presses on its faces in every state (effective stress). The
open-close iteration solves with fixed states, updates them from the gaps,
and repeats until no state changes.

The strength (tan phi, c, tensile strength) may differ per crack and per pair of bodies
([[cracks]] joints, [[interfaces]]): ``JointLaw.at`` gives the law of each contact point as
arrays, which every function here takes as it takes the scene's one law.

Sign conventions: g = u_b - u_a is the jump from face a to face b, g_n = g . n with n from a to
b (g_n < 0 is interpenetration), g_t = g . t; sigma_n = -k_n g_n is the compression carried.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from .points import ContactPoints

OPEN, STICK, SLIP = 0, 1, 2
STATE_NAMES = ("open", "stick", "slip")
#: automatic normal penalty: this many times the Young's modulus over h, Pa/m, of the softer of
#: the two bodies a contact point joins (of the body, across a crack)
PENALTY_FACTOR = 100.0
#: shear penalty relative to the normal one
SHEAR_RATIO = 0.4


@dataclass(frozen=True)
class JointLaw:
    """Penalty springs and Mohr-Coulomb strength. ``tan_phi``, ``cohesion``, ``tensile`` are
    the default law's (floats), or, once taken ``at`` contact points, per point ((m,) arrays);
    so are ``k_n`` and ``k_s`` (the default law's: the stiffest body's automatic penalty).
    ``crack_strength`` (ncracks, 3) and ``pair_strength`` (nbodies, nbodies, 3) hold
    [tan phi, c, tensile strength] of each crack's faces and of each pair of bodies (the
    default where the scene gives none); None: the default everywhere. ``body_k_n``
    (nbodies,): each body's automatic normal penalty (PENALTY_FACTOR E / h), a pair of faces
    taking the softer one's; None: ``k_n`` everywhere (a penalty the scene gives)."""

    k_n: float | np.ndarray             # Pa/m
    k_s: float | np.ndarray             # Pa/m
    tan_phi: float | np.ndarray
    cohesion: float | np.ndarray        # Pa
    tensile: float | np.ndarray         # Pa
    crack_strength: np.ndarray | None = field(default=None, compare=False, repr=False)
    pair_strength: np.ndarray | None = field(default=None, compare=False, repr=False)
    body_k_n: np.ndarray | None = field(default=None, compare=False, repr=False)

    def penalty(self, body_a: np.ndarray, body_b: np.ndarray) -> np.ndarray:
        """k_n (m,) of pairs of faces of the bodies ``body_a``, ``body_b``: the softer body's
        automatic penalty (a stiff body's would make the springs thousands of times stiffer
        than the soft one they hold: states that flip on round-off of the geometry), or the
        scene's one penalty."""
        if self.body_k_n is None:
            return np.full(len(body_a), float(self.k_n))
        return np.minimum(self.body_k_n[np.asarray(body_a)], self.body_k_n[np.asarray(body_b)])

    def strength(self, crack_a: np.ndarray, crack_b: np.ndarray, body_a: np.ndarray,
                 body_b: np.ndarray) -> np.ndarray:
        """[tan phi, c, tensile] (m, 3) of pairs of faces: a face of crack k (>= 0) has that
        crack's law, a body's boundary (-1) the law of the pair of bodies; a pair of faces
        takes the lesser of its two faces' values (two faces of one crack: the crack's; two
        bodies' boundaries: the interface's)."""
        base = np.array([self.tan_phi, self.cohesion, self.tensile], float)
        if self.pair_strength is not None:
            between = self.pair_strength[np.asarray(body_a), np.asarray(body_b)]
        else:
            between = np.tile(base, (len(body_a), 1))
        crack_table = self.crack_strength
        side = []
        for crack in (np.asarray(crack_a), np.asarray(crack_b)):
            out = between.copy()
            on = crack >= 0
            out[on] = crack_table[crack[on]] if crack_table is not None else base
            side.append(out)
        return np.minimum(side[0], side[1])

    def at(self, crack_a: np.ndarray, crack_b: np.ndarray, body_a: np.ndarray,
           body_b: np.ndarray) -> JointLaw:
        """The law per pair of faces (see ``strength`` and ``penalty``): k_n, k_s, tan_phi,
        cohesion, tensile as (m,)."""
        s = self.strength(crack_a, crack_b, body_a, body_b)
        k_n = self.penalty(body_a, body_b)
        return replace(self, k_n=k_n, k_s=SHEAR_RATIO * k_n, tan_phi=s[:, 0].copy(),
                       cohesion=s[:, 1].copy(), tensile=s[:, 2].copy())

    def at_points(self, points: ContactPoints, piece_body: np.ndarray) -> JointLaw:
        """The law at static contact points (both faces on the points' crack, or the two
        bodies' boundaries), ``piece_body`` the body of each piece."""
        return self.at(points.crack, points.crack, piece_body[points.piece_a],
                       piece_body[points.piece_b])


def _strength_row(friction_angle: float, cohesion: float, tensile_strength: float) -> list[float]:
    return [float(np.tan(np.radians(friction_angle))), float(cohesion), float(tensile_strength)]


def joint_law(young_max: float, h: float, penalty: float, friction_angle: float,
              cohesion: float, tensile_strength: float, cracks: Sequence = (),
              interfaces: Sequence = (), bodies: int = 0,
              body_young: Sequence[float] | None = None) -> JointLaw:
    """The law of the scene; penalty 0 means automatic: PENALTY_FACTOR * E / h with E the
    softer body's of a pair of faces (``body_young``, each body's modulus), else E_max.

    ``cracks``: per crack, its own law (anything with friction_angle (degrees), cohesion and
    tensile_strength, e.g. a scene's Joints) or None for the default; ``interfaces``:
    (body a, body b, law) between ``bodies`` bodies."""
    k_n = penalty if penalty > 0 else PENALTY_FACTOR * young_max / h
    body_k_n = (PENALTY_FACTOR * np.asarray(body_young, float) / h
                if penalty <= 0 and body_young is not None else None)
    default = _strength_row(friction_angle, cohesion, tensile_strength)
    crack_table = None
    if any(c is not None for c in cracks):
        crack_table = np.array([default if c is None else
                                _strength_row(c.friction_angle, c.cohesion, c.tensile_strength)
                                for c in cracks])
    pair_table = None
    if interfaces:
        n = max(bodies, 1 + max(max(a, b) for a, b, _ in interfaces))
        pair_table = np.tile(np.array(default), (n, n, 1))
        for a, b, j in interfaces:
            pair_table[a, b] = pair_table[b, a] = _strength_row(j.friction_angle, j.cohesion,
                                                                j.tensile_strength)
    return JointLaw(k_n, SHEAR_RATIO * k_n, default[0], float(cohesion), float(tensile_strength),
                    crack_table, pair_table, body_k_n)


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
    strength = max(float(np.max(law.cohesion, initial=0.0)),
                   float(np.max(law.tensile, initial=0.0)))
    return np.maximum(excess, 0.0), max(mean, strength, np.finfo(float).tiny)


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
    strong = np.broadcast_to((np.asarray(law.cohesion) > 0) | (np.asarray(law.tan_phi) > 0),
                             reverse.shape)
    new[reverse & strong] = STICK
    free = reverse & ~strong
    sign[free] = np.sign(g_t[free])
    return new, sign

"""Material damping of the bodies in the dynamic stage: stiffness-proportional (Rayleigh)
damping C = b K, with b the scene's ``[dynamic] stiffness_damping`` (s; 0: none).

A mode of circular frequency w of the bodies takes the damping ratio b w / 2; a rigid motion
(K v = 0) and the contact springs take none, so a body sliding or falling as a rigid one moves
as without it. Why pmm has it: an undamped elastic body sliding under Coulomb friction on
its penalty springs is unstable (friction-induced mode coupling: the friction's dependence
on the normal stress joins two of the body's modes into a pair that grows; the wet incline
of docs/scene.md, a 1 m x 0.3 m block with E = 50 MPa: a 65 Hz pair with a damping ratio of
-0.112, growing as exp(46 t)), and average acceleration resolves that growth better the
shorter the step, so the slide does not converge in dt. A damping ratio above the pair's
negative one at its frequency (b >= 2 x 0.112 / (2 pi 65 Hz) = 5.5e-4 s there) makes the
steady slide stable. It damps every elastic vibration too (a 10 Hz mode with b = 1e-3 s:
3.1 % of critical), so it is off by default.

In the Newmark step (pmm.dynamic_stage) the velocity at the step's end is
v_{n+1} = v* + c1 du with c1 = gamma / (beta dt), v* = v_n + dt (1 - gamma) a_n - c1 p (p the
predictor), so C v_{n+1} puts c1 b K on the operator (K scaled by 1 + c1 b) and -b K v* on
the right-hand side. The linear K is the reference one: a body turned by theta is damped on
its rigid turn by about sin(theta) of the rate (the operator's turned tangent is left
undamped).
"""

from __future__ import annotations

import numpy as np


class StiffnessDamping:
    """C = b K of the dynamic stage's K (``b`` in s; 0: no damping, every method a no-op)."""

    def __init__(self, b: float):
        self.b = float(b)

    def __bool__(self) -> bool:
        return self.b > 0

    def stiffness_scale(self, dt: float, beta: float, gamma: float) -> float:
        """The factor of K in the step's operator: 1 + b gamma / (beta dt)."""
        return 1.0 + self.b * gamma / (beta * dt)

    def start_velocity(self, v: np.ndarray, a: np.ndarray, pred: np.ndarray, dt: float,
                       beta: float, gamma: float) -> np.ndarray:
        """v*: the step's end velocity without its increment's share c1 du."""
        return v + dt * (1.0 - gamma) * a - gamma / (beta * dt) * pred

    def force(self, K_times, v: np.ndarray) -> np.ndarray:
        """-b K v (``K_times``: x -> K x), the damping force of a velocity ``v``."""
        return -self.b * K_times(v)

    def dissipation_rate(self, K_times, v: np.ndarray) -> float:
        """v' C v (W per m of thickness): the power the damping takes out."""
        return self.b * float(v @ K_times(v))

"""The benchmark registry: each reference problem, the quantity read off it, its closed form and
its source, the mesh sizes of the quick and the full run, and (where cheap) the same problem by
plain P1 finite elements for the error-against-run-time comparison.

A benchmark's ``measure(h)`` builds the problem at mesh size h, solves it on one rank and returns
the quantity. Solves shared by two benchmarks (the Griffith crack's K_I and opening) are cached,
and both report the wall time of the solve and of their own evaluation.

The dynamic benchmarks are measured against the time step dt (``resolution = "dt"``) on a fixed
mesh; each runs the scene through pmm's stages in this process (``solve.run_dynamic``), and
``duration`` is the simulated time, so that seconds / (duration / dt) is the cost of a step.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Callable

import numpy as np

from . import builders as B
from . import exact
from .solve import Moved, Solved, run_dynamic, run_scene, solve, solve_contact


@dataclass(frozen=True)
class Benchmark:
    name: str
    quantity: str
    reference: float
    source: str
    full: tuple[float, ...]                 # mesh sizes h (or time steps dt) of the full run
    quick: tuple[float, ...]                # of --quick
    measure: Callable[[float], float] | None = None
    resolution: str = "h"                   # "h" or "dt": what the rate is fitted against
    fem: Callable[[float], float] | None = None     # the same quantity by P1 finite elements
    fem_full: tuple[float, ...] = ()
    fem_quick: tuple[float, ...] = ()
    needs: str | None = None                # what must land before it can run
    note: str = ""
    reuse: bool = False                     # reads the solves of the benchmark before it
    a: float | None = None                  # the crack's (half) length: h is also given as a/N
    duration: float | None = None           # simulated seconds of a dynamic run


# -- cached solves -------------------------------------------------------------------------------

#: the wall time of every solve done, by (builder, h): a benchmark that reads a cached solve
#: reports that solve's time plus its own evaluation
SOLVE_SECONDS: dict[tuple[str, float], float] = {}


def clear_solves() -> None:
    _solved.cache_clear()
    _moved.cache_clear()
    _solved_friction.cache_clear()
    SOLVE_SECONDS.clear()


@lru_cache(maxsize=8)
def _solved(builder: str, h: float) -> tuple[Solved, float]:
    t0 = time.perf_counter()
    s = solve(getattr(B, builder)(h))
    SOLVE_SECONDS[builder, h] = time.perf_counter() - t0
    return s, SOLVE_SECONDS[builder, h]


def _friction_law(h: float):
    from ..contact.law import joint_law

    F = B.FRICTION
    return joint_law(F["E"], h, 0.0, F["phi_deg"], F["cohesion"], 0.0)


@lru_cache(maxsize=8)
def _solved_friction(h: float) -> tuple[Solved, float]:
    t0 = time.perf_counter()
    s = solve_contact(B.sheared_crack(h), _friction_law(h))
    SOLVE_SECONDS["sheared_crack", h] = time.perf_counter() - t0
    return s, SOLVE_SECONDS["sheared_crack", h]


@lru_cache(maxsize=8)
def _moved(builder: str, dt: float) -> Moved:
    """A dynamic run by builder name: "column" (to 3/4 of the first period), "column_energy"
    (ten periods, the energy 40 times), "incline" (phi = 20 deg, 1 s), "train" (two blocks,
    TRAIN_PHI, 1 s)."""
    _, T, _ = B.column_constants()
    text = {"column": lambda: B.column_scene(COLUMN_RUN * T, dt, 10**6),
            "column_energy": lambda: B.column_scene(ENERGY_PERIODS * T, dt,
                                                    max(1, round(ENERGY_PERIODS * T / dt / 40))),
            "incline": lambda: B.incline_scene(INCLINE_PHI, dt=dt, every=10**6),
            "train": lambda: B.train_scene(*TRAIN_PHI, dt=dt, every=10**6)}[builder]()
    m = run_dynamic(text)
    SOLVE_SECONDS[builder, dt] = m.seconds
    return m


COLUMN_RUN = 0.75                  # the column's runs for its peak: 3/4 of the first period
ENERGY_PERIODS = 10
INCLINE_PHI = 20.0
#: the two blocks' friction angles in the train: the lower block's, the upper block's (deg)
TRAIN_PHI = (25.0, 15.0)


def _column_peak(dt: float) -> tuple[float, float]:
    """(time, value) of the top's first lowest point, by the parabola through the lowest sample
    and its two neighbours (the samples are dt apart)."""
    h = _moved("column", dt).history
    t, u = h[:, 0], h[:, 2]
    k = int(np.argmin(u))
    a, b, c = u[k - 1], u[k], u[k + 1]
    s = 0.5 * (a - c) / (a - 2 * b + c)
    return float(t[k] + s * dt), float(b - 0.25 * (a - c) * s)


def column_period(dt: float) -> float:
    return 2 * _column_peak(dt)[0]


def column_peak(dt: float) -> float:
    return _column_peak(dt)[1]


def column_energy_drift(dt: float) -> float:
    e = _moved("column_energy", dt).energy
    total = np.array([x["total"] for x in e])
    scale = np.max(np.abs([x["gravity"] for x in e]))
    return float(np.max(np.abs(total - total[0])) / scale)


def incline_slide(dt: float) -> float:
    return float(B.incline_slide(_moved("incline", dt).history)[-1])


def train_slide(dt: float) -> float:
    """The mean of the two blocks' slides at the end of the run (they move as one)."""
    return float(np.mean(B.train_slides(_moved("train", dt).history)[-1]))


def newmark_period_ratio(dt: float, T: float) -> float:
    """Average acceleration's period over the exact one for a mode of period T: (w dt/2) /
    atan(w dt/2) (BENCHMARKS 17)."""
    x = np.pi / T * dt
    return float(x / np.arctan(x))


# -- the quantities ------------------------------------------------------------------------------

def column_settlement(h: float) -> float:
    s, _ = _solved("column", h)
    return float(s.u_at([B.column_top()])[0, 1])


def _kirsch_hole_top() -> np.ndarray:
    return np.array([[1e-9, B.KIRSCH["a"] + 1e-9]])


def kirsch_concentration(h: float) -> float:
    s, _ = _solved("kirsch", h)
    return float(s.smoothed_stress_at(_kirsch_hole_top())[0, 0])


def kirsch_hole_displacement(h: float) -> float:
    s, _ = _solved("kirsch", h)
    return float(s.u_at(_kirsch_hole_top())[0, 1])


def lame_inner_displacement(h: float) -> float:
    s, _ = _solved("lame", h)
    return float(s.u_at([(B.LAME["a"] + 1e-9, 1e-9)])[0, 0])


def timoshenko_tip(h: float) -> float:
    s, _ = _solved("timoshenko", h)
    return float(s.u_at([(B.TIMOSHENKO["L"] - 1e-9, 0.0)])[0, 1])


def _mean_tip_K(s: Solved) -> tuple[float, float]:
    states = s.tips("interaction_integral")
    return (float(np.mean([t.K_I for t in states])), float(np.mean([t.K_II for t in states])))


def griffith_K(h: float) -> float:
    s, _ = _solved("griffith", h)
    return _mean_tip_K(s)[0]


def griffith_opening(h: float) -> float:
    s, _ = _solved("griffith", h)
    return float(s.jump(B.GRIFFITH_CENTRE, (0.0, 1.0))[1])


#: r0 of the Griffith crack's sampled stress (BENCHMARKS 20), in crack half lengths
GRIFFITH_R0 = 0.2


def griffith_sampled_stress(h: float) -> float:
    s, _ = _solved("griffith", h)
    states = s.tips("sampled_stress", r0=GRIFFITH_R0 * B.GRIFFITH["a"])
    return float(np.mean([t.sigma_theta_max for t in states]))


def edge_crack_K(h: float) -> float:
    s, _ = _solved("edge_crack", h)
    (state,) = s.tips("interaction_integral")
    return float(state.K_I)


def inclined_kink(h: float) -> float:
    s, _ = _solved("inclined_crack", h)
    return float(np.degrees(np.mean([t.kink for t in s.tips("interaction_integral")])))


#: r0 of the sampled-stress kink, in crack half lengths: at least 1.5 h at every h of the runs
SAMPLED_R0 = 0.6


def inclined_sampled_kink(h: float) -> float:
    s, _ = _solved("inclined_crack", h)
    states = s.tips("sampled_stress", r0=SAMPLED_R0 * B.INCLINED["a"])
    return float(np.degrees(np.mean([t.kink for t in states])))


def hydro_K(h: float) -> float:
    s, _ = _solved("hydro_edge_crack", h)
    (state,) = s.tips("interaction_integral")
    return float(state.K_I)


def friction_slip(h: float) -> float:
    s, _ = _solved_friction(h)
    return float(s.jump(B.FRICTION["centre"], (0.0, 1.0))[0])


def friction_K_II(h: float) -> float:
    s, _ = _solved_friction(h)
    return _mean_tip_K(s)[1]


# -- the references ------------------------------------------------------------------------------

def _inclined_reference() -> float:
    I = B.INCLINED
    beta = np.radians(I["beta_deg"])
    K0 = I["s"] * np.sqrt(np.pi * I["a"])
    return float(np.degrees(exact.mts_kink(K0 * np.cos(beta) ** 2, K0 * np.sin(beta) * np.cos(beta))))


def _inclined_sampled_reference() -> float:
    I = B.INCLINED
    return float(np.degrees(exact.sampled_kink_exact(I["centre"], np.radians(I["beta_deg"]), I["a"],
                                                     (0.0, I["s"], 0.0), 0.0,
                                                     SAMPLED_R0 * I["a"])))


def _griffith_stress_reference() -> float:
    """sigma_yy = p [x / sqrt(x^2 - a^2) - 1] at x = a + r0 ahead of the tip (BENCHMARKS 20)."""
    a, p = B.GRIFFITH["a"], B.GRIFFITH["p"]
    x = a + GRIFFITH_R0 * a
    return float(p * (x / np.sqrt(x * x - a * a) - 1.0))


def _edge_reference() -> float:
    E = B.EDGE
    a = E["ratio"] * E["W"]
    return float(E["s"] * np.sqrt(np.pi * a) * exact.brown_srawley(E["ratio"]))


_, _COLUMN_T, _COLUMN_S = B.column_constants()
C, K, L, T, G = B.COLUMN, B.KIRSCH, B.LAME, B.TIMOSHENKO, B.GRIFFITH
H_, F = B.HYDRO, B.FRICTION


#: growth steps per crack of the two-holes benchmark: both tips still inside the plate, past
#: each other (x = 12 and 8) and short of the holes ahead, where the paths skim the holes and
#: whether one ends in its hole or runs past turns on a few hundredths of a metre
TWO_HOLES_STEPS = 12


def two_holes_asymmetry(h: float) -> float:
    """The Hausdorff distance (m) between the left crack's path and the point reflection of the
    right one's about the plate centre after TWO_HOLES_STEPS steps each (BENCHMARKS 9; 0 by the
    problem's symmetry), on a grid that is not point-symmetric."""
    import shapely

    P = B.TWO_HOLES
    summary, _, _ = run_scene(B.plate_two_holes_scene(h, max_events=2 * TWO_HOLES_STEPS))
    left, right = (np.array(c["points"]) for c in summary["cracks"])
    if summary["status"] != "completed" or len(left) != len(right):
        return float("inf")
    centre = 0.5 * np.array([P["W"], P["Hp"]])
    return float(shapely.LineString(left).hausdorff_distance(
        shapely.LineString(2 * centre - right)))


def _fem(name: str):
    def run(h: float) -> float:
        from . import fem_p1

        return getattr(fem_p1, name)(h)
    return run


BENCHMARKS: list[Benchmark] = [
    Benchmark("gravity column", "top settlement u_y (m)",
              exact.column_settlement(C["gamma"], C["H"], C["E"], C["nu"]),
              "BENCHMARKS 2: laterally confined column, -gamma H^2 / (2 M)",
              full=(1.0, 0.5, 0.25, 0.125, 0.0625), quick=(1.0, 0.5, 0.25, 0.125),
              measure=column_settlement, fem=_fem("column_settlement"),
              fem_full=(1.0, 0.5, 0.25, 0.125, 0.0625), fem_quick=(1.0, 0.5, 0.25, 0.125)),
    Benchmark("Kirsch plate, stress concentration", "sigma_xx at (0, a), smoothed stress (Pa)",
              3.0 * K["p"], "BENCHMARKS 4: Kirsch (1898), sigma_tt(a, 90 deg) = 3 p",
              full=(0.2, 0.1, 0.05, 0.025, 0.0125), quick=(0.2, 0.1, 0.05),
              measure=kirsch_concentration,
              note="cover-averaged stress (a recovery of pmm.verify: each cover's area-weighted "
                   "mean of its pieces' stresses) at the hole's edge: one-sided averaging at a "
                   "boundary makes it first order"),
    Benchmark("Kirsch plate, hole displacement", "u_y at (0, a) (m)",
              float(exact.kirsch_displacement(np.array([[0.0, K["a"]]]), K["a"], K["p"], K["E"],
                                              K["nu"])[0, 1]),
              "BENCHMARKS 4: Kirsch displacement field (Sukumar et al. 2001 form)",
              full=(0.2, 0.1, 0.05, 0.025, 0.0125), quick=(0.2, 0.1, 0.05),
              measure=kirsch_hole_displacement, reuse=True),
    Benchmark("Lame cylinder", "inner radial displacement u_r(a) (m)",
              float(exact.lame_radial_displacement(L["a"], L["a"], L["b"], L["p_in"], 0.0, L["E"],
                                                   L["nu"])),
              "BENCHMARKS 5: Lame thick cylinder, plane strain",
              full=(0.2, 0.1, 0.05, 0.025, 0.0125), quick=(0.2, 0.1, 0.05, 0.025),
              measure=lame_inner_displacement, fem=_fem("lame_inner_displacement"),
              fem_full=(0.2, 0.1, 0.05, 0.025, 0.0125), fem_quick=(0.2, 0.1, 0.05, 0.025),
              note="quarter annulus, arcs of 256 segments (geometric error ~2e-5)"),
    Benchmark("Timoshenko cantilever", "tip deflection v(L, 0) (m)",
              float(exact.timoshenko_displacement(np.array([[T["L"], 0.0]]), T["L"], T["D"],
                                                  T["P"], T["E"], T["nu"], "stress")[0, 1]),
              "BENCHMARKS 3: Timoshenko & Goodier, L = 48, D = 12, plane stress (0.0089)",
              full=(4.0, 2.0, 1.0, 0.5, 0.25), quick=(4.0, 2.0, 1.0, 0.5),
              measure=timoshenko_tip, fem=_fem("timoshenko_tip"),
              fem_full=(4.0, 2.0, 1.0, 0.5, 0.25), fem_quick=(4.0, 2.0, 1.0, 0.5)),
    Benchmark("Griffith crack, K_I", "K_I, mean of the two tips (Pa m^0.5)",
              exact.griffith_K(G["p"], G["a"]),
              "BENCHMARKS 6: pressurized Griffith crack, p sqrt(pi a); plate 20 a wide loaded "
              "by the exact infinite-plate tractions",
              full=(0.4, 0.2, 0.1, 0.05), quick=(0.4, 0.2, 0.1),
              measure=griffith_K, a=1.0),
    Benchmark("Griffith crack, opening", "opening at the centre (m)",
              float(exact.griffith_opening(0.0, G["p"], G["a"], G["E"], G["nu"])),
              "BENCHMARKS 6: 4 (1 - nu^2) p a / E",
              full=(0.4, 0.2, 0.1, 0.05), quick=(0.4, 0.2, 0.1),
              measure=griffith_opening, reuse=True, a=1.0,
              fem=_fem("griffith_opening"), fem_full=(0.2, 0.1, 0.05, 0.025),
              fem_quick=(0.2, 0.1, 0.05),
              note="first order in h: the grid node nearest each tip is moved onto it "
                   "(pmm.geometry.tipnodes), so the jump reaches the tip and the error is that "
                   "of P1 elements with the tip at a node, -0.36 h/a (below): -0.35 h/a, "
                   "whichever place the tip has in its triangle (with the tips at one place at "
                   "every h: -14.6, -6.9, -3.3 % at h = 0.4, 0.2, 0.1)"),
    Benchmark("Griffith crack, sampled stress", f"sigma_theta_max at r0 = {GRIFFITH_R0:g} a, mean "
              "of the two tips (Pa)", _griffith_stress_reference(),
              "BENCHMARKS 20: the exact stress ahead of the tip, p [x / sqrt(x^2 - a^2) - 1], "
              "x = a + r0 (the K field alone: 1.58 p)",
              full=(0.4, 0.2, 0.1, 0.05), quick=(0.4, 0.2, 0.1),
              measure=griffith_sampled_stress, reuse=True, a=1.0,
              note="Lin & Ku's criterion (the scene's default method): the interaction "
                   "integral's K field plus the regular stress: its constant the integral's "
                   "(T, the faces' stress), the rest fitted on whole triangles 3 h to "
                   "max(r0, 3 h) + 7 h ahead (x1, x2 per component and the r^(1/2) and "
                   "r^(-3/2) Williams terms, the latter left out at r0); K_I's error enters "
                   "x 1.96 (at h = a/10 K_I is -0.9 %, alone -1.8 %)"),
    Benchmark("edge crack, K_I", "K_I at a/W = 0.5 (Pa m^0.5)", _edge_reference(),
              "BENCHMARKS 7: Brown-Srawley F(a/W) (Tada's F is 0.8% higher at most); this "
              "strip's own K_I (body-fitted P1 graded to the tip, "
              "pmm.verify.fem_p1.edge_crack_K) is 0.25 % below it",
              full=(0.04, 0.02, 0.01, 0.005, 0.0035), quick=(0.04, 0.02, 0.01),
              measure=edge_crack_K, a=B.EDGE["ratio"] * B.EDGE["W"],
              note="first order in h; a node on the tip (pmm.geometry.tipnodes) makes it "
                   "smooth in where the tip falls in its triangle: at h = 0.02 seven depths "
                   "across one triangle (a = 0.500 to 0.518) give -3.1 to -3.8 %, rising with "
                   "a as the exact value does, and at a grid node, an edge's middle or a "
                   "triangle's centre -3.5, -3.1, -3.3 %"),
    Benchmark("inclined crack, kink", "MTS kink angle at beta = 45 deg (deg)",
              _inclined_reference(),
              "BENCHMARKS 8: Erdogan & Sih MTS with the exact K_I, K_II (K_II/K_I = 1: -53.13 deg)",
              full=(0.4, 0.2, 0.1, 0.05), quick=(0.4, 0.2, 0.1),
              measure=inclined_kink, a=1.0, note="interaction-integral K_I, K_II, then the MTS angle"),
    Benchmark("inclined crack, sampled kink", "sampled-stress kink at r0 = 0.6 a, beta = 45 deg "
              "(deg)", _inclined_sampled_reference(),
              "BENCHMARKS 8: the direction of the largest sigma_tt at r0 in the exact "
              "infinite-plate field (Westergaard); the GMTS angle (Smith, Ayatollahi & Pavier "
              "2001) keeps only its K and T terms and is -53.13 deg here (T = 0 at 45 deg)",
              full=(0.4, 0.2, 0.1, 0.05), quick=(0.4, 0.2, 0.1),
              measure=inclined_sampled_kink, reuse=True, a=1.0,
              note="Lin & Ku's criterion (the scene's default method): the largest sigma_tt on "
                   "a circle of radius r0 (1-degree steps, refined by a parabola) of the "
                   "interaction integral's K field plus the fitted regular stress (see the "
                   "Griffith crack's sampled stress); the GMTS keeps only the K and T terms of "
                   "the exact field at r0"),
    Benchmark("hydro-gravity edge crack, K_I", "K_I, water to the surface (Pa m^0.5)",
              exact.hydro_edge_crack_K(H_["gamma_w"], H_["gamma"], H_["nu"], H_["a"],
                                       B.HYDRO_BODY_FACTOR),
              "BENCHMARKS 19: 0.683 (gamma_w - K0 gamma) a sqrt(pi a) (Tada, half-space) times "
              f"{B.HYDRO_BODY_FACTOR:.3f}, the 10 a x 8 a confined body's factor (body-fitted P1 "
              "graded to the tip, pmm.verify.fem_p1.hydro_edge_crack_K)",
              full=(0.2, 0.1, 0.05, 0.025), quick=(0.2, 0.1, 0.05),
              measure=hydro_K, a=1.0,
              note="the interaction integral has its body-force term; against the half-space's "
                   "0.683 alone the error would be 5% lower: the rollers 5 a either side and the "
                   "fixed base 8 a down shield the crack"),
    Benchmark("closed crack with friction, slip", "slip at the centre (m)",
              exact.frictional_slip(F["tau"], F["sigma"], F["phi_deg"], F["cohesion"], F["a"],
                                    F["E"], F["nu"]),
              "BENCHMARKS 12: Coulomb slip, 4 (1 - nu^2) (tau - c - mu sigma_n) a / E",
              full=(0.2, 0.1, 0.05, 0.025), quick=(0.2, 0.1, 0.05),
              measure=friction_slip, a=1.0,
              note="the base segment held at the remote field's displacement; the traction-free "
                   "crack under tau - mu sigma alone (no contact) has the same slip within 1 % "
                   "at h = a/10; a node on each tip, so the jump reaches it"),
    Benchmark("closed crack with friction, K_II", "K_II, mean of the two tips (Pa m^0.5)",
              B.friction_driving_shear() * np.sqrt(np.pi * F["a"]),
              "BENCHMARKS 12: K_II = (tau - c - mu sigma_n) sqrt(pi a)",
              full=(0.2, 0.1, 0.05, 0.025), quick=(0.2, 0.1, 0.05),
              measure=friction_K_II, reuse=True, a=1.0,
              note="with the converged contact state's spring tractions on the faces (a "
                   "hat-weighted line fit along the crack, extended over the last 3 h to the "
                   "tips)"),
    # -- dynamics: against dt on a fixed mesh
    Benchmark("block on an incline", f"slide d(1 s), alpha = 30, phi = {INCLINE_PHI:g} deg (m)",
              B.incline_sliding(INCLINE_PHI),
              "BENCHMARKS 10: g (sin alpha - cos alpha tan phi) t^2 / 2 (0.906 m)",
              full=(0.05, 0.02, 0.01, 0.005), quick=(0.05, 0.02, 0.01), measure=incline_slide,
              resolution="dt", duration=1.0,
              note="DDA's Newmark (beta = 1/2, gamma = 1) as the test of the dynamic stage runs "
                   "it; h = 0.3, penalty contact with Coulomb friction; constant acceleration is "
                   "integrated exactly, the error is the contact's elastic start"),
    Benchmark("two blocks in a train", f"common slide d(1 s), alpha = 30, phi = "
              f"{TRAIN_PHI[0]:g} (lower) and {TRAIN_PHI[1]:g} deg (upper) (m)",
              B.train_acceleration(*TRAIN_PHI) / 2,
              "BENCHMARKS 11: a t^2 / 2, a = g [sin alpha - cos alpha (mA tan phiA + mB tan "
              "phiB) / (mA + mB)], equal masses",
              full=(0.05, 0.02, 0.01, 0.005), quick=(0.05, 0.02, 0.01), measure=train_slide,
              resolution="dt", duration=1.0,
              note="the block on an incline's scene with a second block behind the first, the "
                   "friction per block by [[interfaces]], the face between them frictionless "
                   "(the closed form has no shear there); the mean of the two blocks' slides"),
    Benchmark("column, first period", "T_1 = 2 x time of the top's first lowest point (s)",
              _COLUMN_T, "BENCHMARKS 17: T_1 = 4 H / c, c = sqrt(M / rho)",
              full=tuple(_COLUMN_T / n for n in (10, 20, 40, 80, 160)),
              quick=tuple(_COLUMN_T / n for n in (10, 20, 40, 80)), measure=column_period,
              resolution="dt", duration=COLUMN_RUN * _COLUMN_T,
              note="gravity at t = 0 on the confined column (1 m x 10 m, h = 0.5), average "
                   "acceleration; Newmark alone predicts T (w dt/2) / atan(w dt/2): "
                   + ", ".join(f"{newmark_period_ratio(_COLUMN_T / n, _COLUMN_T) - 1:+.2e} at "
                               f"T/{n}" for n in (10, 20, 40, 80, 160))),
    Benchmark("column, peak", "top's first lowest u_y (m)", -2 * _COLUMN_S,
              "BENCHMARKS 18: twice the static settlement, gamma H^2 / M, at T/2",
              full=tuple(_COLUMN_T / n for n in (10, 20, 40, 80, 160)),
              quick=tuple(_COLUMN_T / n for n in (10, 20, 40, 80)), measure=column_peak,
              resolution="dt", duration=COLUMN_RUN * _COLUMN_T, reuse=True,
              note="the same runs as the period; the parabola's lowest value"),
    Benchmark("column, energy", f"max |E(t) - E(0)| over {ENERGY_PERIODS} periods / max |work of "
              "gravity| (E = kinetic + strain - work of gravity)", 0.0,
              "BENCHMARKS 16: Newmark average acceleration conserves energy",
              full=tuple(_COLUMN_T / n for n in (10, 20, 40, 80)),
              quick=tuple(_COLUMN_T / n for n in (10, 20, 40)), measure=column_energy_drift,
              resolution="dt", duration=ENERGY_PERIODS * _COLUMN_T,
              note="error = the drift itself, from the first step on (with the contact force "
                   "at the step's end the first step takes the start's force itself, no "
                   "regularized acceleration)"),
    # -- crack paths
    Benchmark("plate with two holes, path symmetry", "Hausdorff distance between the left "
              f"crack's path and the point reflection of the right one's after "
              f"{TWO_HOLES_STEPS} steps (m)", 0.0,
              "BENCHMARKS 9: Bittencourt et al. 1996, 20 x 10 plate, holes r = 2 at (3, 7) and "
              "(17, 3), edge cracks of 1 from (0, 2.85) and (20, 7.15), top displaced, da = 1: "
              "point-symmetric about (10, 5)",
              full=(0.5, 0.25, 0.125), quick=(0.5, 0.25), measure=two_holes_asymmetry,
              note=f"error = the asymmetry itself after {TWO_HOLES_STEPS} steps per crack, on a "
                   "grid not point-symmetric about the centre (on a point-symmetric one, "
                   "examples/plate_two_holes.toml, the whole paths agree within 2e-5 m); "
                   "interaction integral"),
]

"""Limit-equilibrium factor of safety (pmm.stability): BENCHMARKS 14 and a two-plane surface."""

import numpy as np
import pytest

from pmm.stability import crack_then_drain, factor_of_safety, hydrostatic, split_at_level

H, PSI_F, PSI_P, Z, ZW, C, PHI, GAMMA, GW = 30.0, 60.0, 30.0, 15.0, 3.75, 20e3, 30.0, 25e3, 9810.0


def priest():
    """Priest's example, mirrored so that the slope faces +x: mass, surface (crack mouth,
    crack bottom, toe) split at the water level, and the Hoek & Bray water."""
    toe, crest = np.array([0.0, 0.0]), np.array([-H / np.tan(np.radians(PSI_F)), H])
    xb = -(H - Z) / np.tan(np.radians(PSI_P))
    mouth, bottom = np.array([xb, H]), np.array([xb, H - Z])
    level = H - Z + ZW
    surface, = split_at_level(np.array([mouth, bottom, toe]), level)
    return np.array([toe, crest, mouth, bottom]), surface, crack_then_drain(surface, 2, level, GW)


def test_hoek_bray_planar_benchmark_14():
    mass, surface, p = priest()
    r = factor_of_safety(mass, surface, C, np.tan(np.radians(PHI)), p, GAMMA)
    assert r.method == "planar (Hoek & Bray)"
    assert r.factor == pytest.approx(1.049, abs=5e-4)          # Priest: FS = 1.049
    # the closed form of BENCHMARKS 14 with the same numbers
    psp, psf = np.radians(PSI_P), np.radians(PSI_F)
    W = GAMMA * H**2 / 2 * ((1 - (Z / H) ** 2) / np.tan(psp) - 1 / np.tan(psf))
    A, U, V = (H - Z) / np.sin(psp), GW * ZW * (H - Z) / np.sin(psp) / 2, GW * ZW**2 / 2
    fs = (C * A + (W * np.cos(psp) - U - V * np.sin(psp)) * np.tan(np.radians(PHI))) / (
        W * np.sin(psp) + V * np.cos(psp))
    assert r.weight == pytest.approx(W, rel=1e-12)
    assert r.factor == pytest.approx(fs, rel=1e-12)


def test_spencer_on_a_plane_equals_the_planar_form():
    mass, surface, p = priest()
    r = factor_of_safety(mass, surface, C, np.tan(np.radians(PHI)), p, GAMMA, method="spencer")
    assert r.method == "Spencer"
    assert r.factor == pytest.approx(1.049, abs=5e-4)


def test_two_planes_spencer_against_two_wedges():
    """A kinked surface (crack bottom -> knee -> toe): Spencer's F and theta satisfy the force
    equilibrium of two wedges split by a vertical line at the knee, solved here independently
    with the interwedge force inclined at Spencer's theta."""
    mass, surface, p = priest()
    knee = np.array([-8.0, 5.0])
    mass = np.array([mass[0], mass[1], mass[2], mass[3], knee])
    level = H - Z + ZW
    surf, = split_at_level(np.array([surface[0], surface[2], knee, mass[0]]), level)
    water = crack_then_drain(surf, 2, level, GW)
    tp = np.tan(np.radians(PHI))
    r = factor_of_safety(mass, surf, C, tp, water, GAMMA, slices=40, method="spencer")
    assert r.method == "Spencer"
    finer = factor_of_safety(mass, surf, C, tp, water, GAMMA, slices=160, method="spencer")
    assert finer.factor == pytest.approx(r.factor, rel=1e-5)      # converged in the slices
    # two wedges: upper on surf[2]->knee, lower on knee->toe, interface x = knee
    th = np.radians(r.theta_deg)
    e = np.array([np.cos(th), np.sin(th)])
    def area(poly):
        x, y = poly[:, 0], poly[:, 1]
        return 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    crest_y = H
    top_at = lambda x: np.interp(x, [mass[1][0], mass[0][0]], [H, 0.0]) if x > mass[1][0] else H
    upper = np.array([surf[2], knee, [knee[0], top_at(knee[0])], mass[1], mass[2]])
    lower = np.array([knee, mass[0], [knee[0], top_at(knee[0])]])
    V = GW * ZW**2 / 2
    p_b, p_k = water[2], water[3]
    def wedge(a, b, W, F, ext, pa, pb):
        d = b - a; l = np.linalg.norm(d); al = np.arctan2(-d[1], d[0])
        U = 0.5 * (pa + pb) * l
        Wn = W * np.cos(al) - ext[0] * np.sin(al)
        Wd = W * np.sin(al) + ext[0] * np.cos(al)
        return (Wd - (C * l + (Wn - U) * tp) / F) / (np.cos(al + th) + np.sin(al + th) * tp / F)
    Q1 = wedge(surf[2], knee, GAMMA * area(upper), r.factor, (V, 0.0), p_b, p_k)
    Q2 = wedge(knee, mass[0], GAMMA * area(lower), r.factor, (0.0, 0.0), p_k, 0.0)
    assert abs(Q1 + Q2) < 1e-6 * GAMMA * area(mass)
    assert 1.0 < r.factor < 1.2                    # the knee adds a flatter, stronger toe


@pytest.mark.parametrize("level", [None, 15.0, 22.0, 30.0])
def test_model_water_planar_and_spencer_agree(level):
    """Standing crack water (hydrostatic from the level on every face below it, uplift on
    the whole plane): Spencer on the plane gives the planar value; more water, lower FS."""
    mass, surface, _ = priest()
    tp = np.tan(np.radians(PHI))
    s, = split_at_level(surface[[0, 2, 3]], level)
    w = hydrostatic(s, level, GW)
    planar = factor_of_safety(mass, s, C, tp, w, GAMMA)
    spencer = factor_of_safety(mass, s, C, tp, w, GAMMA, method="spencer")
    assert spencer.method == "Spencer"
    assert spencer.factor == pytest.approx(planar.factor, rel=1e-7)
    dry = factor_of_safety(mass, surface[[0, 2, 3]], C, tp, np.zeros(3), GAMMA)
    assert planar.factor <= dry.factor


def test_a_zigzag_path_turns_back():
    from pmm.stability import turns_back
    _, surface, _ = priest()
    assert not turns_back(surface)
    zigzag = np.array([[27.0, 20.0], [27.0, 16.0], [26.3, 15.0], [27.1, 14.0], [26.6, 13.0],
                       [31.3, 5.0]])
    assert turns_back(zigzag) and turns_back(zigzag * [-1, 1])

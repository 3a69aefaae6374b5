"""Outside checks, sixth pass: the VTK time series as ParaView reads it.

The series is read with VTK's own readers (pyvista's PVDReader, the reader ParaView uses for
a .pvd, .vtu and .pvtu alike), not meshio, and judged against closed forms:

- BENCHMARKS 17-18's laterally confined column (H = 4, B = 0.6, E = 3e7, nu = 0.25,
  20 kN/m^3, h = 0.2, dt = T1 / 40, every 2nd step written), gravity applied at t = 0 from
  rest. Every mode of a fixed-free bar under a uniform load has w_n T1 / 2 = (2n - 1) pi, so
  at T1 / 2 the whole field is twice the static one (u_y = -2 (gamma / M) (H y - y^2 / 2),
  sigma_yy = -2 gamma (H - y), sigma_xx = K0 sigma_yy) and at T1 it is back at zero. The
  frames' times are the steps' physical times, the contract's point and cell data are there
  with their shapes, `von_mises` is the plane-strain one (sigma_zz = nu (sxx + syy)), the
  probes are the series' fields at their points, and the two-rank .pvtu series is the
  one-rank one.
- A horizontal joint through the same column (at y = 1.5, phi 30, k_n = 1e10), water standing
  in it to 3.0 m: the crack-face series carries water_pressure = gamma_w (3 - 1.5), the
  contact's sigma_n = gamma (H - 1.5) - that pressure (the weight above is carried by contact
  and water together), gap_normal = -sigma_n / k_n, stick, no shear to speak of, and the
  faces' mean displacement is the column's settlement at 1.5 m plus half the penetration.
"""

from __future__ import annotations

import json
import os
import re

import numpy as np
import pytest

from runner import run_cli, run_scene

pv = pytest.importorskip("pyvista")
pytest.importorskip("petsc4py")

E, NU, GAMMA, H, B, X0 = 3.0e7, 0.25, 2.0e4, 4.0, 0.6, 0.1
M = E * (1 - NU) / ((1 + NU) * (1 - 2 * NU))
K0 = NU / (1 - NU)
T1 = 4 * H / np.sqrt(M / (GAMMA / 9.81))
SETTLE = GAMMA * H**2 / (2 * M)                 # 4.444 mm
INNER = (0.33, 2.71)                            # a probe inside, off every grid line


def column(dt: float = T1 / 40, duration: float = 1.25 * T1, static: bool = False,
           joint: str = "") -> str:
    """The confined column, gravity on at t = 0 (static = false) or after a static stage;
    ``joint``: extra tables (a crack and its water)."""
    analysis = ("[analysis]\nstatic = false\ndynamic = \"on\"\n" if not static else
                "[analysis]\ndynamic = \"on\"\n")
    if joint:
        analysis = "[analysis]\ndynamic = \"off\"\n"
    return f"""[scene]
name = "col"
[mesh]
size = 0.2
origin = [0.013, 0.029]
[material]
young = {E!r}
poisson = {NU!r}
unit_weight = {GAMMA!r}
[domain]
boundary = [[{X0}, 0.0], [{X0 + B}, 0.0], [{X0 + B}, {H}], [{X0}, {H}]]
{joint}[[supports]]
side = "bottom"
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
{analysis}[dynamic]
duration = {duration!r}
time_step = {dt!r}
[output]
every = 2
[[probes]]
name = "top"
point = [{X0 + B / 2}, {H}]
[[probes]]
name = "in"
point = [{INNER[0]}, {INNER[1]}]
"""


def frames(pvd) -> list:
    """(time, grid) of every frame of a .pvd, as VTK reads it (pieces merged)."""
    reader = pv.PVDReader(str(pvd))
    out = []
    for t in reader.time_values:
        reader.set_active_time_value(t)
        m = reader.read()[0]
        if isinstance(m, pv.MultiBlock):
            m = m.combine()
        out.append((t, m))
    return out


def at(grid, point) -> np.ndarray:
    """The displacement at ``point`` from the vertices of the cell that holds it, by the
    linear field through them (each piece's field is linear; VTK's own interpolation on a
    polygon cell is not)."""
    cell = grid.get_cell(grid.find_containing_cell([point[0], point[1], 0.0]))
    p = grid.points[cell.point_ids][:, :2]
    a = np.c_[np.ones(len(p)), p]
    u = grid.point_data["displacement"][cell.point_ids][:, :2]
    coef = np.linalg.lstsq(a, u, rcond=None)[0]
    return np.array([1.0, *point]) @ coef


@pytest.fixture(scope="module")
def sudden(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sudden")
    s = run_scene(tmp, column(), "col")
    return tmp, s, frames(tmp / "out_col" / "col.pvd")


def test_frames_are_the_written_steps_at_their_physical_times(sudden):
    """50 steps of T1 / 40, every 2nd written: 26 frames at k 2 dt (no static stage: offset
    0), each with the contract's fields in their shapes, one body, one material, one part, the
    pieces tiling the column."""
    _, s, fr = sudden
    dt = T1 / 40
    assert s["dynamic"]["steps"] == 50 and s["dynamic"]["offset"] == 0.0
    t = np.array([f[0] for f in fr])
    assert t == pytest.approx(2 * dt * np.arange(26), rel=1e-12, abs=1e-15)
    for _, m in fr[::5]:
        n = m.n_cells
        assert m.point_data["displacement"].shape == (m.n_points, 3)
        assert np.all(m.point_data["displacement"][:, 2] == 0.0)
        assert m.cell_data["stress"].shape == (n, 3)
        for name in ("von_mises", "body", "material", "part"):
            assert m.cell_data[name].shape == (n,), name
            if name != "von_mises":
                assert set(np.unique(m.cell_data[name])) == {0}, name
        assert m.compute_cell_sizes()["Area"].sum() == pytest.approx(B * H, rel=1e-12)


def test_at_half_the_period_the_whole_field_is_twice_the_static_one(sudden):
    """Measured at T1 / 2: top -1.9988 x the static settlement; u_y everywhere within 0.45 %
    of 2 x the settlement of the exact profile; sigma_yy within 4.2 % of 2 gamma H at worst
    (the higher modes, period-elongated) and 0.8 % in the median; sigma_xx = K0 sigma_yy to
    0.26 %; von Mises the plane-strain formula to round-off. At T1 the field is back at zero
    (u_y within 0.7 % of 2 x the settlement)."""
    _, _, fr = sudden
    t = np.array([f[0] for f in fr])
    top = []
    for _, m in fr:
        top.append(m.point_data["displacement"][m.points[:, 1] > H - 1e-9, 1].mean())
    i = int(np.argmin(top))
    assert t[i] == pytest.approx(T1 / 2, abs=1e-9)
    assert top[i] == pytest.approx(-2 * SETTLE, rel=3e-3)
    for k, twice in ((i, True), (int(np.argmin(abs(t - T1))), False)):
        m = fr[k][1]
        y = m.points[:, 1]
        exact_u = -2 * (GAMMA / M) * (H * y - y**2 / 2) if twice else 0 * y
        assert np.abs(m.point_data["displacement"][:, 1] - exact_u).max() < 0.01 * 2 * SETTLE
        cy = m.cell_centers().points[:, 1]
        st = m.cell_data["stress"]
        exact_s = -2 * GAMMA * (H - cy) if twice else 0 * cy
        err = np.abs(st[:, 1] - exact_s) / (2 * GAMMA * H)
        assert err.max() < 0.07 and np.median(err) < 0.015
        assert np.abs(st[:, 0] - K0 * st[:, 1]).max() < 0.005 * 2 * GAMMA * H
        sz = NU * (st[:, 0] + st[:, 1])
        vm = np.sqrt(0.5 * ((st[:, 0] - st[:, 1])**2 + (st[:, 1] - sz)**2 + (sz - st[:, 0])**2)
                     + 3 * st[:, 2]**2)
        assert m.cell_data["von_mises"] == pytest.approx(vm, rel=1e-9, abs=1e-9 * vm.max())


def test_the_probes_are_the_series_fields_at_their_points(sudden):
    """The probe `in` at every written step: the linear field of the cell that holds it in
    that frame (measured to 1e-17 m)."""
    _, s, fr = sudden
    rec = {round(r["time"] / (T1 / 40)): r for r in s["probes"]["in"]}
    for t, m in fr:
        r = rec[round(t / (T1 / 40))]
        assert r["time"] == pytest.approx(t, abs=1e-15)
        assert at(m, INNER) == pytest.approx(r["displacement"], abs=1e-12 * 2 * SETTLE + 1e-15)


def test_the_two_rank_pvtu_series_is_the_one_rank_series(sudden, tmp_path):
    """mpirun -n 2: each frame a .pvtu of one piece per rank; merged, the same cells (by their
    centres) with the same fields (measured 2e-8 Pa of stresses up to 1.6e5), the same times."""
    one = sudden[2]
    s = run_scene(tmp_path, column(), "col", ranks=2)
    assert s["ranks"] == 2
    text = (tmp_path / "out_col" / "col.pvd").read_text()
    assert all(f.endswith(".pvtu") for f in re.findall(r'file="([^"]+)"', text))
    two = frames(tmp_path / "out_col" / "col.pvd")
    assert len(two) == len(one)
    for (ta, ma), (tb, mb) in zip(one, two):
        assert ta == tb
        assert ma.n_cells == mb.n_cells
        ca, cb = ma.cell_centers().points, mb.cell_centers().points
        ia, ib = np.lexsort((ca[:, 0], ca[:, 1])), np.lexsort((cb[:, 0], cb[:, 1]))
        assert ca[ia] == pytest.approx(cb[ib], abs=1e-12)
        for name in ("body", "material", "part"):
            assert np.array_equal(ma.cell_data[name][ia], mb.cell_data[name][ib]), name
        scale = 2 * GAMMA * H
        assert ma.cell_data["stress"][ia] == pytest.approx(mb.cell_data["stress"][ib],
                                                             abs=1e-9 * scale)


@pytest.fixture(scope="module")
def after_static(tmp_path_factory):
    """The column after its static stage, dynamic = "on", an eighth of a period."""
    tmp = tmp_path_factory.mktemp("after")
    return tmp, run_scene(tmp, column(duration=T1 / 8, static=True), "col")


def test_a_static_stage_then_the_dynamic_one_continue_one_time_axis(after_static):
    """static = true, dynamic = "on": the static step at time 0, the dynamic stage's steps at
    1 + t (offset 1, the one static step): every frame's time is a probe record's, the first
    dynamic frame at 1.0 and the last at 1 + duration."""
    tmp, s = after_static
    assert s["dynamic"]["offset"] == 1.0
    t = [f[0] for f in frames(tmp / "out_col" / "col.pvd")]
    assert t[0] == 0.0 and t[1] == 1.0
    assert t[-1] == pytest.approx(1.0 + T1 / 8, rel=1e-12)
    times = {r["time"] for r in s["probes"]["top"]}
    assert all(any(abs(x - y) < 1e-12 for y in times) for x in t)
    stages = [r["stage"] for r in s["probes"]["top"]]
    assert stages[0] == "static" and set(stages[1:]) == {"dynamic"}


def test_a_column_at_rest_after_its_static_stage_steps_on_without_cuts(after_static):
    """The column of this file after its static stage (dynamic = "on", dt = T1 / 40, an eighth
    of a period) stays at the static settlement in 5 steps. It used to cut its step again and
    again ("the rotation correction did not settle in 30 iterations": 98 steps where 5 do; over
    half a period 330 steps and 56 factorizations where 20 do): the fixed point was judged
    against the step's right-hand side, at rest the static state's round-off out of balance,
    while the correction's own round-off (1e-10 N of 0.17 N) is that of the pieces' internal
    forces, of the order of the loads; now the larger of the two is the scale."""
    _, s = after_static
    top = [r["displacement"][1] for r in s["probes"]["top"]]
    assert np.abs(np.array(top) - top[0]).max() < 1e-6 * SETTLE
    assert s["dynamic"]["steps"] <= 6


JOINT = """[[cracks]]
points = [[0.1, 1.5], [0.7, 1.5]]
[water]
level = 3.0
exit = "standing"
[joints]
friction_angle = 30.0
[contact]
penalty = 1.0e10
"""


def test_the_crack_face_series_of_a_water_filled_joint(tmp_path):
    """Measured: water_pressure 14715.00002 against 14715 Pa; sum sigma_n L = 21171.0 N/m
    against (gamma 2.5 - 14715) x 0.6 = 21171; sigma_n per segment within 0.33 % of 35285 Pa;
    gap = -sigma_n / k_n to round-off; all stick; |tau| < 170 Pa (0.5 % of sigma_n); the
    faces' mean u_y -2.7092 to -2.7103 mm against -2.7101 (the settlement at 1.5 m plus half
    the 3.53 um penetration); the top settles by 4.4444 mm + the penetration."""
    s = run_scene(tmp_path, column(joint=JOINT), "col")
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    fr = frames(tmp_path / "out_col" / "col_cracks.pvd")
    assert [f[0] for f in fr] == [0.0]
    m = fr[-1][1]
    assert set(m.cell_data.keys()) >= {"crack", "state", "water_pressure", "gap_normal",
                                       "sigma_n", "tau"}
    length = m.compute_cell_sizes()["Length"]
    assert length.sum() == pytest.approx(B, rel=1e-9)
    p = 9810.0 * (3.0 - 1.5)
    sn = GAMMA * (H - 1.5) - p
    assert m.cell_data["water_pressure"] == pytest.approx(p, rel=1e-8)
    assert (m.cell_data["sigma_n"] * length).sum() == pytest.approx(sn * B, rel=1e-6)
    assert m.cell_data["sigma_n"] == pytest.approx(sn, rel=0.01)
    assert m.cell_data["gap_normal"] == pytest.approx(-m.cell_data["sigma_n"] / 1e10, rel=1e-9)
    assert set(np.unique(m.cell_data["state"])) == {1}
    assert set(np.unique(m.cell_data["crack"])) == {0}
    assert np.abs(m.cell_data["tau"]).max() < 0.01 * sn
    gap = sn / 1e10
    y = 1.5
    exact = -(GAMMA / M) * (H * y - y**2 / 2) - gap / 2
    assert m.point_data["displacement"][:, 1] == pytest.approx(exact, rel=2e-3)
    top = s["probes"]["top"][-1]["displacement"][1]
    assert top == pytest.approx(-SETTLE - gap, rel=1e-3)


def wave_force(t: float, y: float) -> float:
    """The compression carried across the height y of the column under gravity applied at
    t = 0, over gamma (H - y): the modal series of the fixed-free bar,
    sum 2 / (H k_n^2) cos(k_n y) (1 - cos(c k_n t)) / (H - y), k_n = (2n - 1) pi / (2 H)."""
    k = (2 * np.arange(1, 20001) - 1) * np.pi / (2 * H)
    c = 4 * H / T1
    return float(np.sum(2 / (H * k**2) * np.cos(k * y) * (1 - np.cos(c * k * t))) / (H - y))


def test_a_dry_joint_carries_the_column_s_wave(tmp_path):
    """The joint of the test above, dry, in the column under sudden gravity (no static stage,
    1.05 T1): the crack-face series has a frame for every frame of the main series, and the
    faces carry sum sigma_n L = B sigma_yy(1.5 m, t) of the continuous column (BENCHMARKS 18's
    wave, its modal series) half a step before the frame's time: the default Newmark takes
    the contact force at each step's end as the step's impulse, so the faces report the step's
    mean force; within 0.1 gamma (H - 1.5) B at every frame (against the frame's own time 0.13;
    0.066 when the contact force was taken at both ends of a step; the
    exact curve is piecewise linear in t, the mesh rounds its corners), 2.033 at T1 / 2
    against 2 (2.017 before); the faces stuck while they carry, open at t = 0 and from 0.95 T1 on (nothing
    to carry: an interface takes no tension). About 8 s."""
    joint = "[[cracks]]\npoints = [[0.1, 1.5], [0.7, 1.5]]\n[joints]\nfriction_angle = 30.0\n" \
            "[contact]\npenalty = 1.0e10\n"
    text = column(duration=1.05 * T1, joint=joint).replace(
        '[analysis]\ndynamic = "off"\n', '[analysis]\nstatic = false\ndynamic = "on"\n')
    s = run_scene(tmp_path, text, "col")
    assert s["dynamic"]["steps"] == 42
    faces = frames(tmp_path / "out_col" / "col_cracks.pvd")
    bulk = frames(tmp_path / "out_col" / "col.pvd")
    assert [f[0] for f in faces] == [f[0] for f in bulk]
    for t, m in faces:
        exact = wave_force(max(t - T1 / 80, 0.0), 1.5)     # the step's mean: dt / 2 back
        if m.n_cells == 0:
            force, states = 0.0, {0}
        else:
            force = (m.cell_data["sigma_n"] * m.compute_cell_sizes()["Length"]).sum()
            force /= GAMMA * (H - 1.5) * B
            states = set(np.unique(m.cell_data["state"]))
        assert abs(force - exact) < 0.1, (t / T1, force, exact)
        if 0.1 < t / T1 < 0.9:
            assert 0 not in states, t / T1
        if abs(t - T1 / 2) < 1e-9:
            assert force == pytest.approx(2.0, abs=0.04)


@pytest.mark.skipif(not os.environ.get("PMM_OUTSIDE6_SLOW"),
                    reason="over 10 s: set PMM_OUTSIDE6_SLOW=1 (about 20 s)")
def test_the_series_of_a_rain_that_cuts_a_mass_off(tmp_path):
    """test_outside2_slope's 12 m slope, water 14 -> 15 m in two steps, 0.05 s of dynamics:
    growth at 14.5 m runs through in 6 unstable events. The series as VTK reads it: static
    frames at 0, 1, ..., 7 (7: the cut, not solved), the dynamic ones at 8 + t (offset 8, the
    static steps written); `part` 0 before the cut, 0 and 1 from it on; the cut frame carries
    the state the dynamic stage starts from (static step 1, solved at 14.5 m before event 1):
    at the probe `mass` the same displacement as frame 1 and the first dynamic frame, the
    probe records too; the crack faces of the cut frame have zero fields; the pieces tile the
    body at every frame (by their polygons: VTK's own cell-size filter counts the one
    non-convex piece at the toe's corner 0.095 m^2 too large)."""
    import shapely

    from test_outside2_slope import slope

    s = run_scene(tmp_path, slope("[water]\nlevel = 15.0\nstart_level = 14.0\n"
                                  "increments = 2\n", duration=0.05), "sl")
    st = s["static"]
    assert st["separated"] and st["steps"] == 8 and s["dynamic"]["offset"] == 8.0
    assert st["dynamic_start"]["static_step"] == 1
    out = tmp_path / "out_sl"
    fr, faces = frames(out / "sl.pvd"), frames(out / "sl_cracks.pvd")
    times = [f[0] for f in fr]
    assert times == [f[0] for f in faces]
    assert times[:9] == [float(k) for k in range(9)]
    assert times[8:] == pytest.approx([8.0 + 0.01 * k for k in range(6)], abs=1e-12)
    xc = 25.0 - 12.0 / np.tan(np.radians(82.0))
    body = shapely.Polygon([[0, 0], [45, 0], [45, 4], [25, 4], [xc, 16], [0, 16]])
    mass = (xc - 1.0, 12.0)
    for k, (t, m) in enumerate(fr):
        assert set(np.unique(m.cell_data["part"])) == ({0} if k < 7 else {0, 1}), t
        off, conn = m.cell_offsets, m.cell_connectivity
        area = sum(shapely.Polygon(m.points[conn[off[i]:off[i + 1]], :2]).area
                   for i in range(m.n_cells))
        assert area == pytest.approx(body.area, rel=1e-9), t
    start = at(fr[1][1], mass)
    assert at(fr[7][1], mass) == pytest.approx(start, rel=1e-12)
    assert at(fr[8][1], mass) == pytest.approx(start, rel=1e-9)
    first = [r for r in s["probes"]["mass"] if r["stage"] == "dynamic"][0]
    assert first["time"] == 8.0 and first["displacement"] == pytest.approx(start, rel=1e-9)
    cut = faces[7][1]
    for name in ("state", "sigma_n", "tau", "water_pressure", "gap_normal"):
        assert np.all(cut.cell_data[name] == 0), name

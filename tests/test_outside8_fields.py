"""Outside checks, eighth pass: the output fields of the VTU series, read with meshio, against
hand values, on one rank and on two.

Three bodies stacked on rollers (sides held in x, the base fixed), 1 m wide: rock (E = 5e8,
nu = 0.2, 25 kN/m^3) from y = 0 to 1, soil (E = 2e7, nu = 0.35, 18 kN/m^3) from 1 to 2, rock
again from 2 to 2.5, a pressure p = 10 kPa on the top, friction 30 degrees between them
(`[joints]`), h = 0.1 off the grid's round numbers. Laterally confined: sigma_yy = -(p + the
weight above), sigma_xx = K0 sigma_yy with K0 = nu / (1 - nu) in plane strain and nu in plane
stress, no shear; sigma_zz = nu (sigma_xx + sigma_yy) in plane strain, 0 in plane stress, in
von Mises. The top settles by the integral of sigma_yy / M over the column (M = E (1 - nu) /
((1 + nu)(1 - 2 nu)) or E / (1 - nu^2)) plus the penetration sigma_n / k_n at each interface,
k_n = 100 E_soft / h = 2e10 Pa/m (docs/scene.md, `[contact] penalty`).

What SCENE.md and docs/scene.md name: point data `displacement` (3 components, m, z = 0);
cell data `stress` (xx, yy, xy, Pa), `von_mises`, `body`, `material`, `part`, one value per
piece (`mesh.elements` of them); the crack-face series of the two interfaces with `crack`
(-1 between bodies), `state`, `water_pressure`, `gap_normal`, `sigma_n`, `tau` and point data
`displacement`. On two ranks each step is a .pvtu of one .vtu piece per rank, the pieces
together the one-rank cells.
"""

from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from runner import run_cli

pytest.importorskip("petsc4py")
meshio = pytest.importorskip("meshio")

P = 1.0e4
#: (bottom, top, E, nu, unit weight) of the three bodies, bottom to top
LAYERS = ((0.0, 1.0, 5.0e8, 0.2, 2.5e4), (1.0, 2.0, 2.0e7, 0.35, 1.8e4),
          (2.0, 2.5, 5.0e8, 0.2, 2.5e4))
H = 0.1
K_N = 100 * 2.0e7 / H


def scene(plane: str) -> str:
    return f"""[scene]
name = "layers8"
plane = "{plane}"
[mesh]
size = {H!r}
origin = [0.017, 0.031]
[materials.rock]
young = 5.0e8
poisson = 0.2
unit_weight = 2.5e4
[materials.soil]
young = 2.0e7
poisson = 0.35
unit_weight = 1.8e4
[[bodies]]
name = "base"
material = "rock"
boundary = [[0, 0], [1, 0], [1, 1], [0, 1]]
[[bodies]]
name = "soil"
material = "soil"
boundary = [[0, 1], [1, 1], [1, 2], [0, 2]]
[[bodies]]
name = "cap"
material = "rock"
boundary = [[0, 2], [1, 2], [1, 2.5], [0, 2.5]]
[[supports]]
side = "left"
fix = "x"
[[supports]]
side = "right"
fix = "x"
[[supports]]
side = "bottom"
fix = "xy"
[[loads]]
side = "top"
pressure = {P!r}
[joints]
friction_angle = 30.0
[analysis]
dynamic = "off"
[[probes]]
name = "top"
point = [0.5, 2.5]
[[probes]]
name = "soil"
point = [0.43, 1.52]
"""


def overburden(y: np.ndarray) -> np.ndarray:
    """-sigma_yy at height y (Pa)."""
    q = np.full_like(y, P)
    for lo, hi, _, _, gamma in LAYERS:
        q += gamma * np.clip(hi - np.maximum(y, lo), 0.0, hi - lo)
    return q


def layer_of(y: np.ndarray) -> np.ndarray:
    return np.searchsorted([1.0, 2.0], y)


def modulus(E: float, nu: float, plane: str) -> float:
    return E * (1 - nu) / ((1 + nu) * (1 - 2 * nu)) if plane == "strain" else E / (1 - nu ** 2)


def settlement(plane: str) -> float:
    """The top's downward displacement by hand (the column and the two interfaces' springs)."""
    total = (overburden(np.array([1.0]))[0] + overburden(np.array([2.0]))[0]) / K_N
    for lo, hi, E, nu, gamma in LAYERS:
        q_top = overburden(np.array([hi]))[0]
        total += (q_top * (hi - lo) + gamma * (hi - lo) ** 2 / 2) / modulus(E, nu, plane)
    return total


def step_files(out: Path, series: str) -> list[Path]:
    """The .vtu files of the series' first step: the file itself, or a .pvtu's pieces."""
    root = ET.parse(out / f"{series}.pvd").getroot()
    first = out / root.find("Collection").find("DataSet").get("file")
    if first.suffix == ".vtu":
        return [first]
    return [first.parent / p.get("Source") for p in ET.parse(first).getroot().iter("Piece")]


def read_cells(files: list[Path]) -> tuple[np.ndarray, dict, list[np.ndarray], np.ndarray]:
    """(cell centroids, cell data by name (n,) or (n, k), cell polygons, point displacement)."""
    cents, polys, data, disp = [], [], {}, []
    for f in files:
        m = meshio.read(f)
        for block in m.cells:
            for cell in block.data:
                polys.append(m.points[cell, :2])
                cents.append(m.points[cell, :2].mean(axis=0))
        for name, arrays in m.cell_data.items():
            data.setdefault(name, []).append(np.concatenate(arrays))
        disp.append(m.point_data["displacement"])
    data = {k: np.concatenate(v) for k, v in data.items()}
    data = {k: v[:, 0] if v.ndim == 2 and v.shape[1] == 1 else v for k, v in data.items()}
    return np.array(cents), data, polys, np.concatenate(disp)


def run(tmp_path: Path, plane: str, ranks: int = 1) -> tuple[dict, Path]:
    (tmp_path / "layers8.toml").write_text(scene(plane))
    done = run_cli(["layers8.toml", "--out", "out", "--quiet"], tmp_path, ranks=ranks)
    assert done.returncode == 0, done.stderr[-2000:]
    out = tmp_path / "out"
    return json.loads((out / "summary.json").read_text()), out


def inside(poly: np.ndarray, x: float, y: float) -> bool:
    """Whether (x, y) lies in the convex polygon (a piece of a square body is convex)."""
    d = np.roll(poly, -1, axis=0) - poly
    cross = d[:, 0] * (y - poly[:, 1]) - d[:, 1] * (x - poly[:, 0])
    return bool(np.all(cross >= -1e-12) or np.all(cross <= 1e-12))


@pytest.mark.parametrize("plane", ["strain", "stress"])
def test_every_field_of_the_series_with_its_size_and_value(tmp_path, plane):
    """Measured (plane strain): sigma_yy within 756 Pa of the hand value at each piece's
    centroid (the pieces' constant stress of a linear field; gamma h / 2 = 1250 Pa),
    sigma_xx / sigma_yy = K0 to 9e-5 in the soil's interior, shear below 330 Pa, von Mises equal
    to the formula to round-off, the top's settlement 1.09452 mm of 1.09452 by hand (with
    3.1 um of the springs), the crack faces' normal force 40 500 and 22 500 N/m to 1e-9."""
    s, out = run(tmp_path, plane)
    assert s["status"] == "completed" and s["static"]["outcome"] == "stands"
    cent, cd, polys, disp = read_cells(step_files(out, "layers8"))
    n = s["mesh"]["elements"]
    assert len(cent) == n
    for name in ("stress", "von_mises", "body", "material", "part"):
        assert name in cd and len(cd[name]) == n, name
    assert cd["stress"].shape == (n, 3)
    assert disp.ndim == 2 and disp.shape[1] == 3 and np.all(disp[:, 2] == 0.0)
    y = cent[:, 1]
    layer = layer_of(y)
    # body, material and part: one each per body, the two rock bodies the same material
    for k in range(3):
        assert len(np.unique(cd["body"][layer == k])) == 1
        assert len(np.unique(cd["part"][layer == k])) == 1
        assert len(np.unique(cd["material"][layer == k])) == 1
    assert len(np.unique(cd["body"])) == 3 and len(np.unique(cd["part"])) == 3
    mat = [cd["material"][layer == k][0] for k in range(3)]
    assert mat[0] == mat[2] != mat[1]
    # the stress by hand
    nu = np.array([LAYERS[k][3] for k in layer])
    k0 = nu / (1 - nu) if plane == "strain" else nu
    sxx, syy, sxy = cd["stress"].T
    gamma_h = 2.5e4 * H / 2
    assert np.abs(syy + overburden(y)).max() < gamma_h
    assert np.abs(sxx + k0 * overburden(y)).max() < k0.max() * gamma_h
    assert np.abs(sxy).max() < 650.0
    interior = (np.abs(y - 1.5) < 0.3) & (np.abs(cent[:, 0] - 0.5) < 0.3)
    np.testing.assert_allclose(sxx[interior] / syy[interior], k0[interior], rtol=3e-4)
    szz = nu * (sxx + syy) if plane == "strain" else 0.0
    vm = np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3 * sxy ** 2)
    np.testing.assert_allclose(cd["von_mises"], vm, rtol=1e-12, atol=1e-9)
    # the probes: the top's settlement by hand; the soil probe's stress that of its piece
    top = s["probes"]["top"][-1]["displacement"]
    assert top[1] == pytest.approx(-settlement(plane), rel=2e-3)
    assert abs(top[0]) < 1e-6 * abs(top[1])
    x0, y0 = 0.43, 1.52
    holding = [i for i, poly in enumerate(polys) if inside(poly, x0, y0)]
    assert holding
    probe = s["probes"]["soil"][-1]["stress"]
    assert any(np.allclose(cd["stress"][i], probe, rtol=1e-9, atol=1e-6) for i in holding)
    # the interfaces in the crack-face series
    cent_f, fd, lines, _ = read_cells(step_files(out, "layers8_cracks"))
    for name in ("crack", "state", "water_pressure", "gap_normal", "sigma_n", "tau"):
        assert name in fd, name
    length = np.array([np.linalg.norm(line[1] - line[0]) for line in lines])
    for level in (1.0, 2.0):
        on = np.abs(cent_f[:, 1] - level) < 1e-6
        assert on.sum() > 0 and length[on].sum() == pytest.approx(1.0, rel=1e-9)
        assert np.all(fd["crack"][on] == -1) and np.all(fd["state"][on] == 1)
        assert np.all(fd["water_pressure"][on] == 0.0)
        force = overburden(np.array([level]))[0]
        assert (fd["sigma_n"][on] * length[on]).sum() == pytest.approx(force, rel=1e-9)
        np.testing.assert_allclose(fd["gap_normal"][on], -fd["sigma_n"][on] / K_N, rtol=1e-6)
        assert np.abs(fd["tau"][on]).max() < 1e-2 * force


def test_two_ranks_write_the_one_rank_cells_in_pieces(tmp_path):
    """mpirun -n 2: a .pvtu whose pieces are the ranks' .vtu files; together the same cells
    (by centroid) with the same fields to the solver's round-off (measured 3.7e-9 Pa of
    40 kPa), and the same crack faces."""
    (tmp_path / "one").mkdir()
    (tmp_path / "two").mkdir()
    s1, out1 = run(tmp_path / "one", "strain")
    s2, out2 = run(tmp_path / "two", "strain", ranks=2)
    assert s2["ranks"] == 2 and s2["mesh"] == s1["mesh"]
    files = step_files(out2, "layers8")
    assert len(files) == 2 and all(f.exists() and f.suffix == ".vtu" for f in files)
    for series in ("layers8", "layers8_cracks"):
        c1, d1, _, u1 = read_cells(step_files(out1, series))
        c2, d2, _, u2 = read_cells(step_files(out2, series))
        assert len(c1) == len(c2), series
        o1, o2 = np.lexsort((c1[:, 0], c1[:, 1])), np.lexsort((c2[:, 0], c2[:, 1]))
        np.testing.assert_allclose(c1[o1], c2[o2], atol=1e-12)
        assert set(d1) == set(d2)
        for name in d1:
            scale = max(np.abs(d1[name]).max(), 1.0)
            np.testing.assert_allclose(d1[name][o1], d2[name][o2], atol=1e-8 * scale,
                                       err_msg=f"{series}: {name}")
    for probe in ("top", "soil"):
        np.testing.assert_allclose(s2["probes"][probe][-1]["displacement"],
                                   s1["probes"][probe][-1]["displacement"], rtol=1e-8, atol=1e-15)
    assert math.isclose(s2["probes"]["top"][-1]["displacement"][1], -settlement("strain"),
                        rel_tol=2e-3)

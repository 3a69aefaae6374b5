"""Serial tests of the VTK series writer and summary.json."""

from __future__ import annotations

import json
import re
import zlib
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import pmm
from pmm.io import PolyData, SeriesWriter, Summary
from pmm.io.vtk import merge_specs

meshio = pytest.importorskip("meshio")

TRIANGLE = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
QUAD = np.array([[2.0, 0.0], [3.0, 0.0], [3.0, 1.0], [2.0, 1.0]])
PENTAGON = np.array([[4.0, 0.0], [5.0, 0.0], [5.5, 0.8], [4.5, 1.5], [3.8, 0.8]])


def three_polygons(scale: float = 1.0) -> PolyData:
    """A triangle, a quadrilateral and a pentagon with the fields of a solver step."""
    polygons = [TRIANGLE, QUAD, PENTAGON]
    n = sum(len(p) for p in polygons)
    return PolyData.from_polygons(
        polygons,
        point_data={"displacement": scale * np.arange(2 * n, dtype=float).reshape(n, 2)},
        cell_data={
            "stress": scale * np.arange(9, dtype=float).reshape(3, 3),
            "von_mises": scale * np.array([1.5, 2.5, np.pi]),
            "body": np.array([0, 1, 1]),
        },
    )


def cell_data_in_file_order(mesh, name: str) -> np.ndarray:
    """meshio splits polygons into blocks by vertex count: stitch them back in order."""
    return np.concatenate([np.asarray(block).reshape(len(block), -1) for block in mesh.cell_data[name]])


def vtu_parts(path: Path) -> tuple[ET.Element, bytes]:
    """The XML of a .vtu without its appended section, and the appended bytes after the '_'."""
    raw = path.read_bytes()
    start = re.search(rb'<AppendedData encoding="raw">\s*_', raw)
    assert start is not None, "no appended raw section"
    stop = raw.rindex(b"\n</AppendedData>")
    return ET.fromstring(raw[:start.start()] + raw[stop + 17:]), raw[start.end():stop]


def vtu_root(path: Path) -> ET.Element:
    return vtu_parts(path)[0]


def appended(path: Path, name: str, dtype: type) -> np.ndarray:
    """Values of the appended, zlib-compressed DataArray ``name``: a UInt64 header (blocks,
    block size, last block size, compressed sizes), then the blocks."""
    root, data = vtu_parts(path)
    assert root.get("compressor") == "vtkZLibDataCompressor"
    element = next(a for a in root.iter("DataArray") if a.get("Name") == name)
    assert element.get("format") == "appended"
    at = int(element.get("offset"))
    nblocks = int(np.frombuffer(data[at:at + 8], "<u8")[0])
    header = np.frombuffer(data[at:at + 8 * (3 + nblocks)], "<u8")
    at += 8 * (3 + nblocks)
    out = b""
    for size in header[3:]:
        out += zlib.decompress(data[at:at + int(size)])
        at += int(size)
    assert len(out) == (nblocks - 1) * int(header[1]) + int(header[2]) if nblocks else not out
    return np.frombuffer(out, np.dtype(dtype).newbyteorder("<"))


def read_pvd(path: Path) -> list[tuple[float, str]]:
    root = ET.parse(path).getroot()
    assert root.get("type") == "Collection"
    return [(float(d.get("timestep")), d.get("file")) for d in root.iter("DataSet")]


@pytest.fixture
def series(tmp_path: Path) -> tuple[SeriesWriter, list[Path]]:
    writer = SeriesWriter(tmp_path, "slope")
    files = [writer.write(0.0, three_polygons(1.0)), writer.write(1.0, three_polygons(2.0))]
    return writer, files


def test_polydata_from_polygons() -> None:
    data = three_polygons()
    assert data.npoints == 12 and data.ncells == 3
    np.testing.assert_array_equal(data.offsets, [0, 3, 7, 12])
    assert PolyData.empty().ncells == 0


def test_polydata_rejects_bad_offsets() -> None:
    with pytest.raises(ValueError):
        PolyData(TRIANGLE, np.array([0, 2]))
    with pytest.raises(ValueError):
        PolyData(TRIANGLE, np.array([0, 3]), cell_data={"body": np.array([0, 1])})


def test_step_files_layout(series, tmp_path: Path) -> None:
    _, files = series
    assert files == [tmp_path / "slope" / "slope_000000.vtu", tmp_path / "slope" / "slope_000001.vtu"]
    assert all(f.is_file() for f in files)
    assert not list(tmp_path.rglob("*.tmp"))


def test_vtu_reads_back_with_meshio(series) -> None:
    _, files = series
    for scale, path in zip((1.0, 2.0), files):
        expected = three_polygons(scale)
        mesh = meshio.read(path)
        np.testing.assert_array_equal(mesh.points[:, :2], expected.points)
        np.testing.assert_array_equal(mesh.points[:, 2], 0.0)
        assert [block.type for block in mesh.cells] == ["polygon"] * 3
        connectivity = [block.data.ravel() for block in mesh.cells]
        np.testing.assert_array_equal(connectivity[0], [0, 1, 2])
        np.testing.assert_array_equal(connectivity[1], [3, 4, 5, 6])
        np.testing.assert_array_equal(connectivity[2], [7, 8, 9, 10, 11])
        displacement = mesh.point_data["displacement"]
        assert displacement.shape == (12, 3)
        np.testing.assert_array_equal(displacement[:, :2], expected.point_data["displacement"])
        np.testing.assert_array_equal(displacement[:, 2], 0.0)
        stress = cell_data_in_file_order(mesh, "stress")
        np.testing.assert_array_equal(stress, expected.cell_data["stress"])
        von_mises = cell_data_in_file_order(mesh, "von_mises").ravel()
        np.testing.assert_array_equal(von_mises, expected.cell_data["von_mises"])
        body = cell_data_in_file_order(mesh, "body").ravel()
        assert np.issubdtype(body.dtype, np.integer)
        np.testing.assert_array_equal(body, [0, 1, 1])
        np.testing.assert_array_equal(mesh.field_data["TimeValue"], [scale - 1.0])


def test_vtu_declares_types_and_component_names(series) -> None:
    _, files = series
    arrays = {a.get("Name"): a for a in vtu_root(files[0]).iter("DataArray")}
    assert arrays["displacement"].get("NumberOfComponents") == "3"
    assert arrays["stress"].get("NumberOfComponents") == "3"
    assert [arrays["stress"].get(f"ComponentName{i}") for i in range(3)] == ["xx", "yy", "xy"]
    assert arrays["body"].get("type") == "Int64"
    assert arrays["von_mises"].get("type") == "Float64"
    assert all(a.get("format") == "appended" for a in arrays.values())
    assert arrays["connectivity"].get("type") == "Int32"


def test_pvd_lists_both_steps(series, tmp_path: Path) -> None:
    writer, files = series
    steps = read_pvd(writer.pvd_path)
    assert writer.pvd_path == tmp_path / "slope.pvd"
    assert [t for t, _ in steps] == [0.0, 1.0]
    assert [tmp_path / f for _, f in steps] == files
    assert all((tmp_path / f).is_file() for _, f in steps)


def test_new_series_replaces_old_one(series, tmp_path: Path) -> None:
    writer = SeriesWriter(tmp_path, "slope")
    assert not writer.pvd_path.exists()
    assert not list((tmp_path / "slope").iterdir())
    writer.write(5.0, three_polygons())
    assert read_pvd(writer.pvd_path) == [(5.0, "slope/slope_000000.vtu")]


def test_other_series_in_same_directory_kept(series, tmp_path: Path) -> None:
    cracks = SeriesWriter(tmp_path, "slope_cracks", cell_kind="polyline")
    segment = PolyData.from_polygons([np.array([[0.0, 0.0], [1.0, -1.0]])], cell_data={"state": np.array([1])})
    path = cracks.write(0.0, segment)
    assert (tmp_path / "slope.pvd").is_file() and len(list((tmp_path / "slope").iterdir())) == 2
    np.testing.assert_array_equal(appended(path, "types", np.uint8), [3])  # VTK_LINE
    np.testing.assert_array_equal(appended(path, "offsets", np.int32), [2])


def test_polylines_are_line_segments_that_meshio_reads(tmp_path: Path) -> None:
    """A polyline of k points is written as k - 1 VTK_LINE segments carrying its cell data."""
    cracks = SeriesWriter(tmp_path, "cracks", cell_kind="polyline")
    lines = [np.array([[0.0, 0.0], [1.0, -1.0]]), np.array([[2.0, 0.0], [2.5, 1.0], [3.0, 1.5]])]
    path = cracks.write(0.0, PolyData.from_polygons(lines, cell_data={"crack": np.array([4, 7])},
                                                    point_data={"gap": np.arange(5.0)}))
    mesh = meshio.read(path)
    assert [block.type for block in mesh.cells] == ["line"]
    np.testing.assert_array_equal(mesh.cells[0].data, [[0, 1], [2, 3], [3, 4]])
    np.testing.assert_array_equal(mesh.cell_data["crack"][0].ravel(), [4, 7, 7])
    np.testing.assert_array_equal(mesh.point_data["gap"].ravel(), np.arange(5.0))


def test_empty_step_serial(tmp_path: Path) -> None:
    writer = SeriesWriter(tmp_path, "empty")
    path = writer.write(0.0, PolyData.empty())
    root = vtu_root(path)
    assert root.find("UnstructuredGrid/Piece").get("NumberOfCells") == "0"
    assert len(appended(path, "connectivity", np.int32)) == 0


def test_merge_specs_from_empty_rank() -> None:
    full = [("stress", "<f8", 3, 4), ("body", "<i4", 1, 4)]
    empty = [("stress", "<f4", 1, 0)]
    specs = merge_specs([empty, full])
    assert [(s.name, s.dtype, s.components) for s in specs] == [("stress", "<f8", 3), ("body", "<i4", 1)]
    with pytest.raises(ValueError):
        merge_specs([[("u", "<f8", 2, 3)], [("u", "<f8", 3, 3)]])


def test_bad_cell_kind(tmp_path: Path) -> None:
    with pytest.raises(ValueError):
        SeriesWriter(tmp_path, "x", cell_kind="hexahedron")


# ------------------------------------------------------------------------------ summary


def read_json(path: Path) -> dict:
    return json.loads(path.read_text())


def test_summary_skeleton(tmp_path: Path) -> None:
    summary = Summary(tmp_path / "summary.json", "slope", ranks=2)
    summary.write()
    data = read_json(tmp_path / "summary.json")
    assert data == {
        "pmm_version": pmm.__version__,
        "scene": "slope",
        "status": "running",
        "error": None,
        "ranks": 2,
        "mesh": {"elements": 0, "covers": 0, "dofs": 0},
        "static": {"steps": 0, "events": 0, "separated": False},
        "dynamic": {"steps": 0, "time": 0.0},
        "bodies": 0,
        "cracks": [],
        "tips": [],
        "events": [],
        "probes": {},
        "timings": {"total": 0.0, "geometry": 0.0, "assemble": 0.0, "solve": 0.0, "output": 0.0},
        "warnings": [],
    }


def test_summary_numpy_and_nan(tmp_path: Path) -> None:
    summary = Summary(tmp_path / "summary.json", "slope", ranks=1)
    summary.update(
        bodies=np.int64(2),
        tips=[{"crack": 0, "point": np.array([27.0, 18.0]), "K_I": float("nan"), "K_II": np.float64(np.nan)}],
    )
    summary.add_probe("crest", {"stage": "static", "step": 0, "displacement": np.zeros(2), "stress": (1.0, np.inf, 0.0)})
    summary.write()
    text = (tmp_path / "summary.json").read_text()
    assert "NaN" not in text and "Infinity" not in text
    data = json.loads(text)
    assert data["bodies"] == 2
    assert data["tips"] == [{"crack": 0, "point": [27.0, 18.0], "K_I": None, "K_II": None}]
    assert data["probes"]["crest"][0]["stress"] == [1.0, None, 0.0]


def test_summary_update_merges_nested(tmp_path: Path) -> None:
    summary = Summary(tmp_path / "summary.json", "slope", ranks=1)
    summary.update(mesh={"elements": 3}, static={"steps": 2}, scene="other")
    assert summary.data["mesh"] == {"elements": 3, "covers": 0, "dofs": 0}
    assert summary.data["static"] == {"steps": 2, "events": 0, "separated": False}
    assert summary.data["scene"] == "other"
    summary.add_probe("crest", {"step": 0})
    summary.add_probe("crest", {"step": 1})
    assert [r["step"] for r in summary.data["probes"]["crest"]] == [0, 1]


def test_summary_timings_serial(tmp_path: Path) -> None:
    summary = Summary(tmp_path / "summary.json", "slope", ranks=1)
    summary.set_timings({"total": np.float64(2.5), "solve": 1.0})
    assert summary.data["timings"] == {"total": 2.5, "geometry": 0.0, "assemble": 0.0, "solve": 1.0, "output": 0.0}


def test_summary_fail_and_complete(tmp_path: Path) -> None:
    path = tmp_path / "out" / "summary.json"
    summary = Summary(path, "slope", ranks=1)
    summary.fail("solver diverged")
    data = read_json(path)
    assert data["status"] == "failed" and data["error"] == "solver diverged"
    summary = Summary(path, "slope", ranks=1)
    summary.complete()
    data = read_json(path)
    assert data["status"] == "completed" and data["error"] is None
    assert not list(path.parent.glob("*.tmp"))


def test_meshio_reads_arrays_of_any_size(tmp_path: Path) -> None:
    """Compressed arrays of many sizes in one appended section (meshio finds each by offset)."""
    rng = np.random.default_rng(7)
    writer = SeriesWriter(tmp_path, "sizes")
    for n in (1, 2, 5, 17, 40):
        polygons = [TRIANGLE + [3.0 * k, 0.0] for k in range(n)]
        cells = {"a": rng.random(n), "b": rng.integers(0, 9, n).astype(np.int32),
                 "c": rng.random((n, 3))}
        data = PolyData.from_polygons(polygons, point_data={"u": rng.random((3 * n, 2))},
                                      cell_data=cells)
        mesh = meshio.read(writer.write(float(n), data))
        np.testing.assert_array_equal(mesh.points[:, :2], data.points)
        np.testing.assert_array_equal(mesh.point_data["u"][:, :2], data.point_data["u"])
        for name, values in cells.items():
            np.testing.assert_array_equal(cell_data_in_file_order(mesh, name).reshape(values.shape),
                                          values)


def test_vtk_reads_the_series(series) -> None:
    """VTK's own XML reader (what ParaView uses) reads the compressed appended pieces."""
    vtk = pytest.importorskip("vtk")
    from vtk.util.numpy_support import vtk_to_numpy
    _, files = series
    reader = vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(str(files[1]))
    reader.Update()
    grid = reader.GetOutput()
    assert grid.GetNumberOfCells() == 3 and grid.GetNumberOfPoints() == 12
    expected = three_polygons(2.0)
    np.testing.assert_array_equal(vtk_to_numpy(grid.GetCellData().GetArray("stress")),
                                  expected.cell_data["stress"])
    np.testing.assert_array_equal(vtk_to_numpy(grid.GetPointData().GetArray("displacement"))[:, :2],
                                  expected.point_data["displacement"])
    assert [grid.GetCellType(c) for c in range(3)] == [7, 7, 7]

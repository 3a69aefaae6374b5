"""Parallel output: run with `mpirun -n 2 python -m pytest tests/mpi/test_io_mpi.py -q`.

Every test is collective. Rank 0 does the checks and broadcasts any failure, so that all
ranks fail together instead of one waiting forever in the next collective call. The file
also passes on one rank (the two-rank tests are skipped).
"""

from __future__ import annotations

import json
import shutil
import tempfile
import traceback
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest

MPI = pytest.importorskip("mpi4py.MPI")
meshio = pytest.importorskip("meshio")

from pmm.io import PolyData, SeriesWriter, Summary  # noqa: E402

COMM = MPI.COMM_WORLD
RANK, SIZE = COMM.rank, COMM.size
two_ranks = pytest.mark.skipif(SIZE < 2, reason="needs at least 2 MPI ranks")


@pytest.fixture
def shared_dir() -> Iterator[Path]:
    """One temporary directory seen by every rank (pytest's tmp_path differs per rank)."""
    path = Path(COMM.bcast(tempfile.mkdtemp(prefix="pmm-io-mpi-") if RANK == 0 else None))
    yield path
    COMM.barrier()
    if RANK == 0:
        shutil.rmtree(path, ignore_errors=True)


def check_on_root(check: Callable[[], None]) -> None:
    """Run check() on rank 0 and fail on every rank if it failed."""
    error = None
    if RANK == 0:
        try:
            check()
        except Exception:
            error = traceback.format_exc()
    error = COMM.bcast(error)
    if error:
        pytest.fail(error, pytrace=False)


def rank_cells(rank: int, scale: float = 1.0, body_dtype: type = np.int64) -> PolyData:
    """rank + 1 unit squares in a row, shifted up by the rank, with body = rank."""
    squares = [np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]) + [1.5 * i, 2.0 * rank] for i in range(rank + 1)]
    n = 4 * len(squares)
    return PolyData.from_polygons(
        squares,
        point_data={"displacement": scale * np.full((n, 2), rank + 1.0)},
        cell_data={
            "stress": np.full((len(squares), 3), float(rank)),
            "von_mises": np.full(len(squares), scale * rank),
            "body": np.full(len(squares), rank, dtype=body_dtype),
        },
    )


def xml_root(path: Path) -> ET.Element:
    """The XML of a VTK file, without the appended raw section of a .vtu."""
    raw = path.read_bytes()
    start, stop = raw.find(b"<AppendedData"), raw.rfind(b"</AppendedData>")
    if start >= 0:
        raw = raw[:start] + raw[stop + len(b"</AppendedData>"):]
    return ET.fromstring(raw)


def pvtu_pieces(path: Path) -> list[Path]:
    root = ET.parse(path).getroot()
    assert root.get("type") == "PUnstructuredGrid"
    return [path.parent / piece.get("Source") for piece in root.iter("Piece")]


def declarations(path: Path, tags: tuple[str, str]) -> dict[str, list[tuple[str, str, str]]]:
    """(Name, type, NumberOfComponents) of the arrays under each of the given section tags."""
    root = xml_root(path)
    return {
        tag: [(a.get("Name"), a.get("type"), a.get("NumberOfComponents")) for a in section]
        for tag in tags
        for section in root.iter(tag)
    }


def check_piece(path: Path, rank: int, scale: float) -> None:
    """A piece reads with meshio and holds the cells of the given rank."""
    mesh = meshio.read(path)
    expected = rank_cells(rank, scale)
    np.testing.assert_array_equal(mesh.points[:, :2], expected.points)
    assert sum(len(block) for block in mesh.cells) == rank + 1
    np.testing.assert_array_equal(mesh.point_data["displacement"][:, :2], expected.point_data["displacement"])
    np.testing.assert_array_equal(mesh.point_data["displacement"][:, 2], 0.0)
    np.testing.assert_array_equal(np.concatenate(mesh.cell_data["body"]).ravel(), rank)
    np.testing.assert_array_equal(np.concatenate(mesh.cell_data["stress"]), expected.cell_data["stress"])


def test_every_rank_writes_its_piece(shared_dir: Path) -> None:
    writer = SeriesWriter(shared_dir, "slope", COMM)
    paths = [writer.write(float(step), rank_cells(RANK, step + 1.0)) for step in range(2)]
    assert paths == [COMM.bcast(p) for p in paths]

    def check() -> None:
        steps = [(float(d.get("timestep")), d.get("file")) for d in ET.parse(writer.pvd_path).getroot().iter("DataSet")]
        assert [t for t, _ in steps] == [0.0, 1.0]
        assert [shared_dir / f for _, f in steps] == paths
        for step, path in enumerate(paths):
            if SIZE == 1:
                assert path.suffix == ".vtu"
                check_piece(path, 0, step + 1.0)
                continue
            assert path.suffix == ".pvtu"
            pieces = pvtu_pieces(path)
            assert [p.name for p in pieces] == [f"slope_{step:06d}_r{r:04d}.vtu" for r in range(SIZE)]
            for rank, piece in enumerate(pieces):
                check_piece(piece, rank, step + 1.0)

    check_on_root(check)


@two_ranks
def test_rank_without_cells_left_out(shared_dir: Path) -> None:
    writer = SeriesWriter(shared_dir, "slope", COMM)
    writer.write(0.0, rank_cells(RANK, body_dtype=np.int32 if RANK == 0 else np.int64))
    last = writer.write(1.0, PolyData.empty() if RANK == 1 else rank_cells(RANK, 2.0))

    def check() -> None:
        first = shared_dir / "slope" / "slope_000000.pvtu"
        assert len(pvtu_pieces(first)) == SIZE
        pieces = pvtu_pieces(last)
        assert [p.name for p in pieces] == [f"slope_000001_r{r:04d}.vtu" for r in range(SIZE) if r != 1]
        assert not (shared_dir / "slope" / "slope_000001_r0001.vtu").exists()
        for path in (first, last):
            index = declarations(path, ("PPointData", "PCellData"))
            assert [name for name, _, _ in index["PCellData"]] == ["stress", "von_mises", "body"]
            assert ("displacement", "Float64", "3") in index["PPointData"]
            assert ("body", "Int64", "1") in index["PCellData"]
            for piece in pvtu_pieces(path):
                declared = declarations(piece, ("PointData", "CellData"))
                assert declared["PointData"] == index["PPointData"]
                assert declared["CellData"] == index["PCellData"]
                rank = int(piece.stem[-4:])
                check_piece(piece, rank, 1.0 if path == first else 2.0)

    check_on_root(check)


def test_all_ranks_empty(shared_dir: Path) -> None:
    writer = SeriesWriter(shared_dir, "cracks", COMM, cell_kind="polyline")
    path = writer.write(0.0, PolyData.empty())

    def check() -> None:
        if SIZE > 1:
            pieces = pvtu_pieces(path)
            assert [p.name for p in pieces] == ["cracks_000000_r0000.vtu"]
            path_piece = pieces[0]
        else:
            path_piece = path
        piece = xml_root(path_piece).find("UnstructuredGrid/Piece")
        assert piece.get("NumberOfCells") == "0" and piece.get("NumberOfPoints") == "0"

    check_on_root(check)


def test_new_series_removes_every_rank_file(shared_dir: Path) -> None:
    SeriesWriter(shared_dir, "slope", COMM).write(0.0, rank_cells(RANK))
    writer = SeriesWriter(shared_dir, "slope", COMM)

    def check() -> None:
        assert not writer.pvd_path.exists()
        assert not list(writer.step_directory.iterdir())

    check_on_root(check)


def test_summary_timings_are_max_over_ranks(shared_dir: Path) -> None:
    path = shared_dir / "summary.json"
    summary = Summary(path, "slope", ranks=SIZE, comm=COMM)
    summary.set_timings({"total": float(RANK + 1), "solve": 10.0 - RANK})
    summary.update(mesh={"elements": 5})
    summary.write()
    assert summary.data["timings"]["total"] == float(SIZE)
    assert summary.data["timings"]["solve"] == 10.0
    COMM.barrier()

    def check() -> None:
        data = json.loads(path.read_text())
        assert data["ranks"] == SIZE
        assert data["timings"] == {"total": float(SIZE), "geometry": 0.0, "assemble": 0.0, "solve": 10.0, "output": 0.0}
        assert data["mesh"] == {"elements": 5, "covers": 0, "dofs": 0}

    check_on_root(check)

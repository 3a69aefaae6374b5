"""A small VTK XML writer for time series of polygon (or line) cells, serial or MPI.

Files written by ``SeriesWriter(DIR, NAME, comm)``::

    DIR/NAME.pvd                        the time series (a ParaView collection)
    DIR/NAME/NAME_000000.vtu            step 0, one rank
    DIR/NAME/NAME_000000.pvtu           step 0, several ranks: index of the pieces below
    DIR/NAME/NAME_000000_r0000.vtu      step 0, the piece of rank 0 (one file per rank)

Every cell owns its vertices (no point is shared between cells), so an opened crack shows as
a gap. A rank writes only the cells it is given (its own pieces); a rank with no cells in a
step writes no piece for it: the .pvtu lists only the pieces written (if every rank is empty,
rank 0 writes an empty piece). Polyline cells are written as VTK_LINE segments (a cell of k
points gives k - 1 segments, each with the cell's data), which meshio and ParaView both read.

Arrays are binary, zlib-compressed, in one appended raw section at the end of the file
(``<AppendedData encoding="raw">``): each array is a UInt64 header (number of blocks, block
size, size of the last block, compressed size of each block) followed by the compressed blocks,
as VTK, ParaView and meshio read it. Connectivity and offsets are Int32 when the piece has
fewer than 2^31 points. 2-component fields are written with 3 components (z = 0) so that
ParaView treats them as vectors. Every file is written to a temporary name and renamed, and the
.pvd is rewritten after each step, so the series is valid while a run goes on and after a crash.
"""

from __future__ import annotations

import os
import re
import secrets
import zlib
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

VTK_LINE = 3
VTK_POLYGON = 7
CELL_TYPES = {"polygon": VTK_POLYGON, "polyline": VTK_LINE}
#: uncompressed bytes per zlib block of an appended array, and the zlib level
BLOCK_SIZE = 1 << 20
ZLIB_LEVEL = 1          # level 6 saves 5% of the bytes for twice the time

_VTK_TYPE_NAMES = {
    "f4": "Float32", "f8": "Float64",
    "i1": "Int8", "i2": "Int16", "i4": "Int32", "i8": "Int64",
    "u1": "UInt8", "u2": "UInt16", "u4": "UInt32", "u8": "UInt64",
}
_HEADER = ' version="1.0" byte_order="LittleEndian" header_type="UInt64"'
_COMPRESSED = _HEADER + ' compressor="vtkZLibDataCompressor"'
DEFAULT_COMPONENT_NAMES: dict[str, tuple[str, ...]] = {"stress": ("xx", "yy", "xy")}


def quoteattr(text: str) -> str:
    """An XML attribute value, quoted: xml.sax.saxutils.quoteattr's result, without loading
    xml.sax (it pulls urllib, http, email and ssl in: 2.6 MiB of every process)."""
    text = text.replace("&", "&amp;").replace(">", "&gt;").replace("<", "&lt;")
    text = text.replace("\n", "&#10;").replace("\r", "&#13;").replace("\t", "&#9;")
    if '"' not in text:
        return f'"{text}"'
    if "'" not in text:
        return f"'{text}'"
    return '"' + text.replace('"', "&quot;") + '"'


# ----------------------------------------------------------------------------------- data


@dataclass
class PolyData:
    """Cells of one rank: each cell a polygon (or polyline) with its own copy of its vertices."""

    points: np.ndarray  # (npoints, 2) float, z = 0 is added on write
    offsets: np.ndarray  # (ncells + 1,) int: cell c uses points[offsets[c]:offsets[c+1]]
    point_data: dict[str, np.ndarray] = field(default_factory=dict)  # (npoints,) or (npoints, k)
    cell_data: dict[str, np.ndarray] = field(default_factory=dict)  # (ncells,) or (ncells, k)

    def __post_init__(self) -> None:
        self.points = np.asarray(self.points, dtype=np.float64)
        if self.points.size == 0:
            self.points = self.points.reshape(0, 2)
        self.offsets = np.asarray(self.offsets, dtype=np.int64).reshape(-1)
        if self.points.ndim != 2 or self.points.shape[1] not in (2, 3):
            raise ValueError(f"points must be (n, 2) or (n, 3), got {self.points.shape}")
        if self.offsets.size == 0 or self.offsets[0] != 0 or self.offsets[-1] != len(self.points):
            raise ValueError("offsets must start at 0 and end at the number of points")
        if np.any(np.diff(self.offsets) < 0):
            raise ValueError("offsets must be non-decreasing")
        _check_lengths(self.point_data, self.npoints, "point")
        _check_lengths(self.cell_data, self.ncells, "cell")

    @property
    def npoints(self) -> int:
        return len(self.points)

    @property
    def ncells(self) -> int:
        return len(self.offsets) - 1

    @classmethod
    def empty(cls) -> PolyData:
        """No cells: what a rank that owns nothing passes to a collective write."""
        return cls(np.zeros((0, 2)), np.zeros(1, dtype=np.int64))

    @classmethod
    def from_polygons(
        cls,
        polygons: Sequence[np.ndarray],
        point_data: dict[str, np.ndarray] | None = None,
        cell_data: dict[str, np.ndarray] | None = None,
    ) -> PolyData:
        """Stack a list of (k_i, 2) vertex arrays into one PolyData."""
        if len(polygons) == 0:
            points = np.zeros((0, 2))
        else:
            points = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in polygons])
        sizes = np.array([len(p) for p in polygons], dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        return cls(points, offsets, dict(point_data or {}), dict(cell_data or {}))


def _check_lengths(arrays: Mapping[str, np.ndarray], n: int, where: str) -> None:
    for name, values in arrays.items():
        if len(values) != n:
            raise ValueError(f"{where} data {name!r} has {len(values)} rows, expected {n}")


# ---------------------------------------------------------------------------- file helpers


def write_atomic(path: str | Path, text: str | bytes | Iterable[bytes]) -> None:
    """Write text (or bytes, or byte chunks one after the other: a large file is never
    joined in memory) to path through a temporary file and os.replace, so readers never see
    half."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        if isinstance(text, str):
            tmp.write_text(text, encoding="utf-8")
        elif isinstance(text, (bytes, bytearray, memoryview)):
            tmp.write_bytes(text)
        else:
            with open(tmp, "wb") as f:
                for chunk in text:
                    f.write(chunk)
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _step_pattern(name: str) -> re.Pattern[str]:
    return re.compile(rf"^{re.escape(name)}_\d{{6}}(_r\d{{4}})?\.p?vtu$")


def remove_stale_steps(directory: Path, name: str, first: int = 0) -> None:
    """Remove the .pvd and step files of an earlier series of the same name (with ``first``:
    only its steps from number ``first`` on, and the .pvd is kept)."""
    if first == 0:
        (directory / f"{name}.pvd").unlink(missing_ok=True)
    steps = directory / name
    if steps.is_dir():
        pattern = _step_pattern(name)
        for entry in steps.iterdir():
            if pattern.match(entry.name) and int(entry.name[len(name) + 1:len(name) + 7]) >= first:
                entry.unlink(missing_ok=True)


# ------------------------------------------------------------------------------ arrays


@dataclass(frozen=True)
class ArraySpec:
    """How one field is declared in every piece: VTK type and component count on file."""

    name: str
    dtype: str  # numpy dtype string, little endian, e.g. "<f8"
    width: int  # components as given (1 for a (n,) array)

    @property
    def components(self) -> int:
        return 3 if self.width == 2 else self.width

    @property
    def vtk_type(self) -> str:
        return _VTK_TYPE_NAMES[np.dtype(self.dtype).str[1:]]


def _file_dtype(dtype: np.dtype) -> np.dtype:
    """The little-endian dtype a field is written with (bool -> UInt8, float16 -> Float32)."""
    dtype = np.dtype(dtype)
    if dtype.kind == "b":
        return np.dtype("<u1")
    if dtype.kind == "f" and dtype.itemsize < 4:
        return np.dtype("<f4")
    if dtype.kind not in "iuf" or dtype.itemsize > 8:
        raise TypeError(f"cannot write arrays of dtype {dtype}")
    return dtype.newbyteorder("<")


def local_specs(arrays: Mapping[str, np.ndarray]) -> list[tuple[str, str, int, int]]:
    """(name, dtype, width, rows) of each field of one rank, to be gathered over ranks."""
    out = []
    for name, values in arrays.items():
        values = np.asarray(values)
        width = 1 if values.ndim == 1 else int(np.prod(values.shape[1:]))
        out.append((name, _file_dtype(values.dtype).str, width, len(values)))
    return out


def merge_specs(per_rank: Sequence[Sequence[tuple[str, str, int, int]]]) -> list[ArraySpec]:
    """One declaration per field name over all ranks; ranks with rows decide type and width."""
    names: dict[str, list[tuple[str, int, int]]] = {}
    for specs in per_rank:
        for name, dtype, width, rows in specs:
            names.setdefault(name, []).append((dtype, width, rows))
    merged = []
    for name, found in names.items():
        decisive = [f for f in found if f[2] > 0] or found
        widths = {w for _, w, _ in decisive}
        if len(widths) != 1:
            raise ValueError(f"field {name!r} has different widths on different ranks: {widths}")
        dtype = _file_dtype(np.result_type(*[np.dtype(d) for d, _, _ in decisive]))
        merged.append(ArraySpec(name, dtype.str, widths.pop()))
    return merged


def _file_rows(values: np.ndarray | None, rows: int, spec: ArraySpec) -> "_Rows":
    """The (rows, components) little-endian array of one field as written to file, made
    a range of rows at a time (the 2-component widening is never done for the whole array)."""
    if values is None:
        if rows:
            raise ValueError(f"field {spec.name!r} is missing on a rank that has {rows} rows")
        values = np.zeros((0, spec.width))
    values = np.asarray(values).reshape(rows, spec.width)
    dtype = np.dtype(spec.dtype)

    def make(a: int, b: int) -> np.ndarray:
        out = values[a:b].astype(dtype, copy=False)
        if spec.width == 2:
            out = np.concatenate([out, np.zeros((b - a, 1), dtype=out.dtype)], axis=1)
        return out

    return _Rows(rows, spec.components * dtype.itemsize, make)


@dataclass(frozen=True)
class _Rows:
    """An array on file given by its rows: ``make(a, b)`` the C-contiguous rows a..b - 1."""

    n: int
    row_bytes: int
    make: Callable[[int, int], np.ndarray]


def _as_rows(values: np.ndarray) -> _Rows:
    """An array given whole, as rows."""
    values = np.ascontiguousarray(values)
    flat = (values.reshape(len(values), int(np.prod(values.shape[1:]))) if values.ndim > 1
            else values.reshape(-1, 1))
    return _Rows(len(flat), flat.shape[1] * values.dtype.itemsize, lambda a, b: flat[a:b])


def _compressed_rows(rows: _Rows) -> list[bytes]:
    """One appended array as chunks: the UInt64 header (blocks, block size, last block size,
    compressed sizes) and the zlib-compressed blocks of the raw little-endian values; the raw
    values are made one block at a time."""
    n_bytes = rows.n * rows.row_bytes
    blocks = []
    for start in range(0, n_bytes, BLOCK_SIZE):
        end = min(start + BLOCK_SIZE, n_bytes)
        r0, r1 = start // rows.row_bytes, -(-end // rows.row_bytes)
        raw = memoryview(np.ascontiguousarray(rows.make(r0, r1))).cast("B")
        skip = r0 * rows.row_bytes
        blocks.append(zlib.compress(raw[start - skip:end - skip], ZLIB_LEVEL))
    last = n_bytes - (len(blocks) - 1) * BLOCK_SIZE if blocks else 0
    header = np.array([len(blocks), BLOCK_SIZE, last, *map(len, blocks)], dtype="<u8")
    return [header.tobytes(), *blocks]


def compressed_block(values: np.ndarray) -> bytes:
    """One appended array: the UInt64 header (blocks, block size, last block size, compressed
    sizes) and the zlib-compressed blocks of the raw little-endian values."""
    return b"".join(_compressed_rows(_as_rows(values)))


class _Appended:
    """The appended section of one file and the DataArray elements that point into it.

    The arrays lie in the section in the reverse of their order in the document: meshio's
    reader of raw appended data looks each array up by offset among elements it has already
    renumbered, and only this order keeps it from taking the wrong one."""

    def __init__(self) -> None:
        self.elements: list[str] = []
        self.blocks: list[list[bytes]] = []     # the compressed chunks of each array

    def data_array(self, attrs: str, values: np.ndarray | _Rows) -> int:
        """Add one array (compressed now: only its compressed bytes are kept); returns its
        place in ``elements`` (filled in by ``document``)."""
        self.elements.append(f"<DataArray{attrs} format=\"appended\" offset=\"{{}}\"/>\n")
        self.blocks.append(_compressed_rows(values if isinstance(values, _Rows) else _as_rows(values)))
        return len(self.blocks) - 1

    def chunks(self, parts: list[str | int], tail: str) -> list[bytes]:
        """The file as byte chunks: ``parts`` (text, or the place of an array), the appended
        section, ``tail`` (written one after the other: never joined in memory)."""
        sizes = np.array([sum(map(len, b)) for b in self.blocks], dtype=np.int64)
        offsets = np.cumsum(sizes[::-1])[::-1] - sizes          # reversed layout
        text = "".join(p if isinstance(p, str) else self.elements[p].format(offsets[p])
                       for p in parts)
        # meshio drops what follows the last newline before </AppendedData>
        return [text.encode("utf-8") + b'<AppendedData encoding="raw">\n_',
                *(c for b in self.blocks[::-1] for c in b),
                b"\n</AppendedData>\n" + tail.encode("utf-8")]

    def document(self, parts: list[str | int], tail: str) -> bytes:
        """The file in one piece (``chunks`` joined)."""
        return b"".join(self.chunks(parts, tail))


def _attributes(spec: ArraySpec, component_names: Mapping[str, Sequence[str]]) -> str:
    attrs = f' type="{spec.vtk_type}" Name={quoteattr(spec.name)} NumberOfComponents="{spec.components}"'
    labels = component_names.get(spec.name, ())
    if len(labels) == spec.components:
        attrs += "".join(f" ComponentName{i}={quoteattr(str(s))}" for i, s in enumerate(labels))
    return attrs


# ------------------------------------------------------------------------------ documents


def line_segments(data: PolyData) -> tuple[np.ndarray, np.ndarray, dict[str, np.ndarray]]:
    """(connectivity, cell of each segment, cell data per segment) of polyline cells written as
    VTK_LINE segments: a cell of k points gives the k - 1 segments joining them in order."""
    n_seg = np.maximum(np.diff(data.offsets) - 1, 0)
    cell = np.repeat(np.arange(data.ncells), n_seg)
    first = np.repeat(data.offsets[:-1], n_seg) + (np.arange(n_seg.sum()) -
                                                   np.repeat(np.cumsum(n_seg) - n_seg, n_seg))
    connectivity = np.stack([first, first + 1], axis=1).ravel()
    return connectivity, cell, {k: np.asarray(v)[cell] for k, v in data.cell_data.items()}


def vtu_document(
    data: PolyData,
    cell_type: int,
    point_specs: Sequence[ArraySpec],
    cell_specs: Sequence[ArraySpec],
    time: float | None = None,
    component_names: Mapping[str, Sequence[str]] = DEFAULT_COMPONENT_NAMES,
) -> bytes:
    """The .vtu file of one piece (XML with an appended raw section)."""
    return b"".join(vtu_chunks(data, cell_type, point_specs, cell_specs, time, component_names))


def vtu_chunks(
    data: PolyData,
    cell_type: int,
    point_specs: Sequence[ArraySpec],
    cell_specs: Sequence[ArraySpec],
    time: float | None = None,
    component_names: Mapping[str, Sequence[str]] = DEFAULT_COMPONENT_NAMES,
) -> list[bytes]:
    """The .vtu file of one piece as byte chunks to write one after the other: each array is
    made and compressed a block at a time, so only its compressed bytes are held."""
    points = data.points

    def point_rows(a: int, b: int) -> np.ndarray:
        out = np.zeros((b - a, 3), dtype="<f8")
        out[:, : points.shape[1]] = points[a:b]
        return out

    index = "<i4" if data.npoints < 2**31 - 1 else "<i8"
    if cell_type == VTK_LINE:
        segments, _, cell_data = line_segments(data)
        connectivity = _as_rows(segments.astype(index))
        offsets = np.arange(2, len(segments) + 1, 2)
    else:
        connectivity = _Rows(data.npoints, np.dtype(index).itemsize,
                             lambda a, b: np.arange(a, b, dtype=index))
        cell_data = data.cell_data
        offsets = data.offsets[1:]
    ncells = len(offsets)
    appended = _Appended()
    parts: list[str | int] = [
        f'<?xml version="1.0"?>\n<VTKFile type="UnstructuredGrid"{_COMPRESSED}>\n<UnstructuredGrid>\n']
    if time is not None:
        parts.append("<FieldData>\n")
        parts.append(appended.data_array(' type="Float64" Name="TimeValue" NumberOfTuples="1"', np.array([time], "<f8")))
        parts.append("</FieldData>\n")
    parts.append(f'<Piece NumberOfPoints="{data.npoints}" NumberOfCells="{ncells}">\n')
    for tag, specs, arrays, rows in (
        ("PointData", point_specs, data.point_data, data.npoints),
        ("CellData", cell_specs, cell_data, ncells),
    ):
        parts.append(f"<{tag}>\n")
        for spec in specs:
            values = _file_rows(arrays.get(spec.name), rows, spec)
            parts.append(appended.data_array(_attributes(spec, component_names), values))
        parts.append(f"</{tag}>\n")
    parts.append("<Points>\n")
    parts.append(appended.data_array(' type="Float64" Name="Points" NumberOfComponents="3"',
                                     _Rows(data.npoints, 24, point_rows)))
    parts.append("</Points>\n<Cells>\n")
    itype = _VTK_TYPE_NAMES[index[1:]]
    parts.append(appended.data_array(f' type="{itype}" Name="connectivity"', connectivity))
    parts.append(appended.data_array(f' type="{itype}" Name="offsets"', offsets.astype(index)))
    parts.append(appended.data_array(' type="UInt8" Name="types"', np.full(ncells, cell_type, dtype="<u1")))
    parts.append("</Cells>\n</Piece>\n</UnstructuredGrid>\n")
    return appended.chunks(parts, "</VTKFile>\n")


def pvtu_document(
    sources: Sequence[str],
    point_specs: Sequence[ArraySpec],
    cell_specs: Sequence[ArraySpec],
    component_names: Mapping[str, Sequence[str]] = DEFAULT_COMPONENT_NAMES,
) -> str:
    """The .pvtu index of the pieces (file names relative to the .pvtu)."""
    parts = [f'<?xml version="1.0"?>\n<VTKFile type="PUnstructuredGrid"{_HEADER}>\n']
    parts.append('<PUnstructuredGrid GhostLevel="0">\n')
    for tag, specs in (("PPointData", point_specs), ("PCellData", cell_specs)):
        parts.append(f"<{tag}>\n")
        parts.extend(f"<PDataArray{_attributes(s, component_names)}/>\n" for s in specs)
        parts.append(f"</{tag}>\n")
    parts.append('<PPoints>\n<PDataArray type="Float64" Name="Points" NumberOfComponents="3"/>\n</PPoints>\n')
    parts.extend(f"<Piece Source={quoteattr(s)}/>\n" for s in sources)
    parts.append("</PUnstructuredGrid>\n</VTKFile>\n")
    return "".join(parts)


def pvd_document(steps: Sequence[tuple[float, str]]) -> str:
    """The .pvd collection of (time, file relative to the .pvd) steps."""
    parts = [f'<?xml version="1.0"?>\n<VTKFile type="Collection"{_HEADER}>\n<Collection>\n']
    parts.extend(
        f'<DataSet timestep="{float(t)!r}" group="" part="0" file={quoteattr(f)}/>\n' for t, f in steps
    )
    parts.append("</Collection>\n</VTKFile>\n")
    return "".join(parts)


# -------------------------------------------------------------------------------- series


class SeriesWriter:
    """A ParaView time series NAME.pvd of steps; one .vtu per rank per step and a .pvtu index
    per step when the communicator has more than one rank (one rank: the .pvd points at the
    .vtu directly). A rank without cells writes no piece that step. Construction and write()
    are collective over comm."""

    def __init__(
        self,
        directory: str | Path,
        name: str,
        comm: Any = None,
        cell_kind: str = "polygon",
        *,
        component_names: Mapping[str, Sequence[str]] = DEFAULT_COMPONENT_NAMES,
        resume: Sequence[tuple[float, str]] | None = None,
    ) -> None:
        """``resume``: the (time, file) steps of a series to continue (a restart): they are
        kept, the step files after them (of the run that was lost) are removed."""
        if cell_kind not in CELL_TYPES:
            raise ValueError(f"cell_kind must be one of {sorted(CELL_TYPES)}, got {cell_kind!r}")
        self.directory = Path(directory)
        self.name = name
        self.comm = comm
        self.cell_type = CELL_TYPES[cell_kind]
        self.component_names = dict(component_names)
        self.rank = 0 if comm is None else comm.rank
        self.size = 1 if comm is None else comm.size
        self.steps: list[tuple[float, str]] = []  # (time, step file relative to the .pvd)
        if resume is not None:
            self.steps = [(float(t), str(f)) for t, f in resume]
        if self.rank == 0:
            if resume is None:
                remove_stale_steps(self.directory, name)
            else:
                remove_stale_steps(self.directory, name, first=len(self.steps))
            self.step_directory.mkdir(parents=True, exist_ok=True)
            if resume is not None:
                write_atomic(self.pvd_path, pvd_document(self.steps))
        self._barrier()

    @property
    def pvd_path(self) -> Path:
        return self.directory / f"{self.name}.pvd"

    @property
    def step_directory(self) -> Path:
        return self.directory / self.name

    def _barrier(self) -> None:
        if self.size > 1:
            self.comm.barrier()

    def _allgather(self, value: Any) -> list[Any]:
        return [value] if self.size == 1 else self.comm.allgather(value)

    def _piece_name(self, step: int, rank: int) -> str:
        return f"{self.name}_{step:06d}_r{rank:04d}.vtu"

    def write(self, time: float, data: PolyData) -> Path:
        """Write one step (collective: every rank passes its own cells, maybe none) and
        rewrite the .pvd. Returns the step file (.pvtu, or .vtu on one rank)."""
        step = len(self.steps)
        gathered = self._allgather(
            (local_specs(data.point_data), local_specs(data.cell_data), data.ncells)
        )
        point_specs = merge_specs([g[0] for g in gathered])
        cell_specs = merge_specs([g[1] for g in gathered])
        # meshio cannot read a piece without cells: leave such ranks out (unless all are empty)
        ranks = [r for r, g in enumerate(gathered) if g[2] > 0] or [0]
        step_file = f"{self.name}_{step:06d}.{'vtu' if self.size == 1 else 'pvtu'}"
        if self.rank in ranks:
            piece = step_file if self.size == 1 else self._piece_name(step, self.rank)
            chunks = vtu_chunks(data, self.cell_type, point_specs, cell_specs, time,
                                self.component_names)
            write_atomic(self.step_directory / piece, chunks)
            del chunks
        self._barrier()
        self.steps.append((float(time), f"{self.name}/{step_file}"))
        if self.rank == 0:
            if self.size > 1:
                sources = [self._piece_name(step, r) for r in ranks]
                index = pvtu_document(sources, point_specs, cell_specs, self.component_names)
                write_atomic(self.step_directory / step_file, index)
            write_atomic(self.pvd_path, pvd_document(self.steps))
        self._barrier()
        return self.step_directory / step_file

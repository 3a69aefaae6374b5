"""What a scene will cost, known before its geometry is built: the number of pieces, the memory
they need, and whether the grid's indices stay exact.

The piece count follows from the bodies' area and the length of their boundaries and cracks;
the memory from a measured figure per piece (BYTES_PER_PIECE: geometry, covers, assembly and
the default MUMPS factorization on one rank, measured on a 10 x 5 m block at h = 0.02 and 0.04
m). A scene that needs more than the memory available on the node is refused with the
estimate, in a fraction of a second, instead of failing after minutes.
"""

from __future__ import annotations

import math
import os

import shapely

from .scene import Scene, SceneError, body_polygon

#: measured peak memory per piece of a static run on one rank, bytes (see the module doc)
BYTES_PER_PIECE = 6000.0
#: pieces per metre of line (a boundary or crack face) per 1 / h: the triangles a line cuts
PIECES_PER_LINE = 3.0
#: cells between the grid origin and the bodies beyond which node coordinates lose exactness
MAX_GRID_INDEX = 2.0 ** 31


def estimated_pieces(scene: Scene) -> float:
    """About how many pieces the bodies cut the grid into (a float: it may be huge)."""
    h = scene.mesh.size
    polygons = [body_polygon(b) for b in scene.bodies]
    area = sum(float(shapely.area(p)) for p in polygons)
    lines = sum(float(shapely.length(p)) for p in polygons)
    lines += sum(2.0 * float(shapely.length(shapely.LineString(c.points))) for c in scene.cracks)
    return area / h / h / (math.sqrt(3.0) / 4.0) + PIECES_PER_LINE * lines / h   # no h * h: it underflows


def available_memory() -> float | None:
    """Bytes of memory available to new work on this node (MemAvailable), or None."""
    try:
        with open("/proc/meminfo") as stream:
            for line in stream:
                if line.startswith("MemAvailable:"):
                    return float(line.split()[1]) * 1024.0
    except OSError:
        pass
    try:
        return float(os.sysconf("SC_AVPHYS_PAGES")) * float(os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return None


def check_resources(scene: Scene, ranks_on_node: int = 1, memory: float | None = None) -> float:
    """Refuse a mesh that cannot fit (SceneError naming mesh.size, or mesh.origin when the grid
    lies too far from the bodies); returns the estimated piece count.

    Every rank holds the whole geometry, so the ranks on one node need ``ranks_on_node`` times
    the memory of one."""
    path, h = scene.path, scene.mesh.size
    pieces = estimated_pieces(scene)
    memory = available_memory() if memory is None else memory
    need = pieces * BYTES_PER_PIECE * max(1, ranks_on_node)
    if not math.isfinite(pieces) or (memory is not None and need > memory):
        have = "" if memory is None else f" of the {memory / 2**30:.3g} GiB available"
        raise SceneError(path, "mesh.size",
                         f"{h:g} m makes about {pieces:.3g} pieces, needing about "
                         f"{need / 2**30:.3g} GiB{have} ({BYTES_PER_PIECE:g} bytes per piece"
                         f"{f' on each of {ranks_on_node} ranks' if ranks_on_node > 1 else ''}); "
                         "use a larger mesh.size")
    ox, oy = scene.mesh.origin
    xs = [x for b in scene.bodies for x, _ in b.boundary]
    ys = [y for b in scene.bodies for _, y in b.boundary]
    cells = max(abs(v - o) for vs, o in ((xs, ox), (ys, oy)) for v in (min(vs), max(vs))) / h
    if not cells <= MAX_GRID_INDEX:
        raise SceneError(path, "mesh.origin",
                         f"the bodies lie {cells:.3g} cells of mesh.size from the grid origin "
                         f"{list(scene.mesh.origin)}, more than {MAX_GRID_INDEX:.3g}: the grid's "
                         "indices and node coordinates would not be exact; put the origin near "
                         "the bodies")
    return pieces

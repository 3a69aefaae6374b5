"""Fragments: parts of the material that the mesh left attached to nothing.

Pure geometry. The pieces joined through shared covers make the parts of the material. A body
whose region (minus the cracks' strips) is one polygon must come out as one part; when the cut
gives more parts than the region has, the extra ones (the smallest) are fragments made by a
feature the mesh cannot resolve, and they would be integrated as free bodies.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import shapely

from .covers import Covers, part_labels
from .pieces import CRACK_GAP, MIN_PIECE, Pieces


@dataclass(frozen=True)
class Fragment:
    body: int
    area: float
    point: tuple[float, float]     # the centroid of its largest piece
    parts: int                     # parts the mesh made of the body
    regions: int                   # parts the body's geometry has


def regions(body: shapely.Polygon, cracks: list[np.ndarray], h: float) -> int:
    """How many parts the body's geometry has once the cracks' strips are cut out."""
    if not cracks:
        return 1
    gap = shapely.buffer(shapely.multilinestrings([shapely.linestrings(c) for c in cracks]),
                         CRACK_GAP * h, quad_segs=2)
    parts = shapely.get_parts(shapely.difference(body, gap))
    return int(np.count_nonzero(shapely.area(parts) > MIN_PIECE * h * h))


def find_fragments(pieces: Pieces, covers: Covers, bodies: list[shapely.Polygon],
                   cracks: list[np.ndarray], h: float, limit: int = 3) -> list[Fragment]:
    """The fragments of every body (at most ``limit`` per body, the largest first)."""
    if len(pieces) == 0:
        return []
    part = part_labels(covers)
    npart = int(part.max()) + 1
    area = np.bincount(part, weights=pieces.area, minlength=npart)
    body_of = np.zeros(npart, dtype=np.int64)
    body_of[part] = pieces.body
    big = np.zeros(npart, dtype=np.int64)
    order = np.lexsort((np.arange(len(part)), -pieces.area, part))   # largest, then first
    big[part[order[::-1]]] = order[::-1]
    return fragments_of(area, body_of, pieces.centroid[big], bodies, cracks, h, limit)


def fragments_of(area: np.ndarray, body_of: np.ndarray, point: np.ndarray,
                 bodies: list[shapely.Polygon], cracks: list[np.ndarray], h: float,
                 limit: int = 3) -> list[Fragment]:
    """The fragments, given each part's area, body and the centroid of its largest piece
    (the parts found on one rank or over several)."""
    found: list[Fragment] = []
    for b, polygon in enumerate(bodies):
        mine = np.flatnonzero(body_of == b)
        expected = regions(polygon, cracks, h)
        if len(mine) <= expected:
            continue
        extra = mine[np.argsort(-area[mine], kind="stable")][expected:]
        for p in extra[:limit]:
            found.append(Fragment(b, float(area[p]), tuple(map(float, point[p])),
                                  len(mine), expected))
    return found

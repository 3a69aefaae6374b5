"""Small-strain validity of a static answer: the largest strain and rotation of the pieces.

pmm is linear (small strains, small rotations): an answer whose strain or rotation goes beyond
SMALL_STRAIN_LIMIT is outside what the equations describe. The strain is constant on a piece,
so its largest principal strain and its rotation (du_y/dx - du_x/dy) / 2 come straight from the
piece's three covers.
"""

from __future__ import annotations

import numpy as np

from .fem.elasticity import piece_strain

#: strain or rotation (radians) beyond which the small-strain answer is not valid
SMALL_STRAIN_LIMIT = 1e-2


def strain_and_rotation(disc, pieces: np.ndarray, piece_u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest principal strain magnitude (m,) and rotation (m,) of ``pieces`` with cover
    displacements ``piece_u`` (m, 6)."""
    B = piece_strain(disc.grid, disc.pieces.tri[pieces])
    e = np.einsum("mij,mj->mi", B, piece_u)
    c = 0.5 * (e[:, 0] + e[:, 1])
    r = np.hypot(0.5 * (e[:, 0] - e[:, 1]), 0.5 * e[:, 2])
    # B's shear row holds d/dy on the x dofs and d/dx on the y dofs
    omega = 0.5 * (np.einsum("mj,mj->m", B[:, 2, 1::2], piece_u[:, 1::2])
                   - np.einsum("mj,mj->m", B[:, 2, 0::2], piece_u[:, 0::2]))
    return np.abs(c) + r, omega


def largest(disc, pieces: np.ndarray, piece_u: np.ndarray) -> dict[str, tuple]:
    """{"strain": (value, piece, (x, y), body), "rotation": (|value|, ...)} over ``pieces``
    (piece -1 when there are none); the place and body come along, so that a rank whose
    geometry is only its share can name another rank's piece."""
    if len(pieces) == 0:
        return {"strain": (0.0, -1, (0.0, 0.0), 0), "rotation": (0.0, -1, (0.0, 0.0), 0)}
    strain, omega = strain_and_rotation(disc, pieces, piece_u)
    out = {}
    for key, v in (("strain", strain), ("rotation", np.abs(omega))):
        k = int(np.argmax(v))
        p = int(pieces[k])
        out[key] = (float(v[k]), p, tuple(map(float, disc.pieces.centroid[p])),
                    int(disc.pieces.body[p]))
    return out


def small_strain_warning(disc, body_names: tuple[str, ...], found: dict[str, tuple[float, int]],
                         step: int) -> str | None:
    """The warning for the largest strain and rotation over every rank (``found`` as from
    ``largest``), or None when both are within SMALL_STRAIN_LIMIT."""
    parts = []
    for key, (value, piece, (x, y), b) in found.items():
        if value > SMALL_STRAIN_LIMIT and piece >= 0:
            name = body_names[b] if b < len(body_names) else f"body{b}"
            parts.append(f"largest {key} {value:.3g} at ({x:.4g}, {y:.4g}) in body '{name}'")
    if not parts:
        return None
    return (f"static step {step}: " + ", ".join(parts) + f": beyond small-strain validity "
            f"({SMALL_STRAIN_LIMIT:g}); the linear answer does not describe such deformations")

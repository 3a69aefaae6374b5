"""Geometry the mesh cannot handle, found once the pieces are cut: refused as bad input."""

from __future__ import annotations

from .discretize import Discretization
from .geometry.fragments import find_fragments
from .problem import Problem
from .scene import Scene, SceneError


def refuse_fragments(scene: Scene, problem: Problem, disc: Discretization) -> None:
    """A part of a body that the mesh left attached to nothing is refused (SceneError naming
    the body's boundary and the fragment's place), never integrated as a free body."""
    found = find_fragments(disc.pieces, disc.covers, problem.bodies,
                           [c.points for c in problem.cracks], problem.h)
    if not found:
        return
    f = found[0]
    body = scene.bodies[f.body]
    key = "domain" if len(scene.bodies) == 1 and body.name == "domain" else f"bodies[{f.body}]"
    where = "; ".join(f"{g.area:.3g} m^2 near ({g.point[0]:.6g}, {g.point[1]:.6g})"
                      for g in found if g.body == f.body)
    raise SceneError(scene.path, f"{key}.boundary",
                     f"the mesh cuts body {body.name!r} into {f.parts} parts where its geometry "
                     f"has {f.regions}: fragments attached to nothing: {where} (a feature or a "
                     "crack within round-off of the boundary that the mesh cannot resolve; "
                     "change the geometry or mesh.size)")

"""Geometry the mesh cannot handle, found once the pieces are cut: refused as bad input."""

from __future__ import annotations

from .discretize import Discretization
from .geometry.fragments import find_fragments
from .problem import Problem
from .scene import Scene, SceneError


def refuse_unsound(scene: Scene, problem: Problem, disc: Discretization) -> None:
    """Refuse what the cut pieces show the mesh cannot handle: fragments, and supports or loads
    that no piece edge carries (SceneError)."""
    refuse_fragments(scene, problem, disc)
    refuse_empty_selections(scene, disc)


def refuse_empty_selections(scene: Scene, disc: Discretization) -> None:
    """Every support and load acts on some length of the pieces' boundaries."""
    for what, items, edges in (("supports", scene.supports, disc.supports),
                               ("loads", scene.loads, disc.loads)):
        for i, (item, e) in enumerate(zip(items, edges)):
            length = e.length.sum()
            if disc.split is not None:      # the rank's window: the sum over every rank
                length = disc.split.sum(float(length))
            if length > 0.0:
                continue
            sel = item.selector
            key = "side" if sel.side is not None else "segment" if sel.segment is not None else "body"
            raise SceneError(scene.path, f"{what}[{i}].{key}",
                             "selects a part of the boundary that no piece of material lies on "
                             "(it is cut away by a crack, or shorter than round-off)")


def refuse_fragments(scene: Scene, problem: Problem, disc: Discretization) -> None:
    """A part of a body that the mesh left attached to nothing is refused (SceneError naming
    the body's boundary and the fragment's place), never integrated as a free body."""
    if disc.split is not None:
        from .parallel.geometry import fragments
        found = fragments(disc.split, disc.pieces, disc.covers, problem.bodies,
                          [c.points for c in problem.cracks], problem.h)
    else:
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

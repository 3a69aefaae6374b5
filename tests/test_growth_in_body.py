"""A growth step that is run out to the nearest boundary stays in the body."""

from __future__ import annotations

import numpy as np
import shapely

from pmm.fracture.growth import new_segment
from pmm.fracture.tips import Tip, TipState
from pmm.problem import problem_from_scene
from pmm.scene import parse_scene


def _toe_problem():
    """A 60-degree face down to a toe at (0, 0), ground on to x = 20, a crack from the crest
    down to just behind the toe (Priest's planar failure with another geometry)."""
    face_top = (-7.2794046853, 20.0)
    return problem_from_scene(parse_scene({
        "scene": {"name": "toe"}, "mesh": {"size": 1.0, "origin": [0.137, 0.291]},
        "material": {"young": 1e9, "poisson": 0.25, "unit_weight": 26e3,
                     "tensile_strength": 0.0},
        "domain": {"boundary": [[-60, -10], [20, -10], [20, 0], [0, 0], list(face_top),
                                [-60, 20]]},
        "cracks": [{"points": [[-17.1377760809, 20], [-17.1377760809, 12],
                               [-0.0409576022, 0.0286788218]]}],
        "supports": [{"side": "bottom", "fix": "xy"}],
        "analysis": {"dynamic": "off"}}))


def test_a_step_run_out_near_the_toe_ends_on_the_face():
    """The step's end lies 0.86 m under the ground beyond the toe, within reach of it; the
    straight run to the ground's nearest point would leave the body through the face and
    cross the air. It ends where it first meets the face instead (it used to end on the
    ground beyond the toe, 0.424 m of its 0.455 m outside the body)."""
    problem = _toe_problem()
    start = np.array([-0.0409576022, 0.0286788218])
    prev = np.array([-17.1377760809, 12.0])
    direction = float(np.arctan2(*(start - prev)[::-1]))
    tip = Tip(crack=0, end=-1, point=start, direction=direction, body=0)
    kink = np.radians(-63.0) - direction
    state = TipState(tip, 1.0, 0.0, 1.0, float(kink), 0.0, True)
    ev = new_segment(problem, state, 1.0)
    assert ev.clipped
    body = shapely.Polygon(problem.bodies[0].boundary.coords)
    run = shapely.LineString([ev.start, ev.end])
    assert run.difference(body.buffer(1e-9)).length < 1e-9        # all of it in the body
    face = shapely.LineString([(0, 0), (-7.2794046853, 20.0)])
    assert face.distance(shapely.Point(ev.end)) < 1e-9            # it ends on the face

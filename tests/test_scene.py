"""Scene files: parsing, defaults, round trip, every bad-input error, and boundary selectors."""

from __future__ import annotations

import copy
import pickle
import tomllib

import numpy as np
import pytest

from pmm.scene import (
    Analysis, Body, Contact, Dynamic, Fracture, Joints, Mesh, Output, Scene, SceneError, Selector,
    load_scene, parse_scene, scene_to_toml,
)
from pmm.selectors import boundary_segments, select_segments

FULL = """
[scene]
name = "slope"
plane = "strain"
gravity = 9.81

[mesh]
size = 0.4
origin = [0.0, 0.0]

[material]
young = 71.82e6
poisson = 0.3
unit_weight = 23.6e3
density = 2405.7
tensile_strength = 11.97e3
fracture_toughness = 9.5e3

[domain]
boundary = [[0, 0], [60, 0], [60, 5], [38.66, 5], [30, 20], [0, 20]]
holes = []

[[cracks]]
points = [[27.0, 20.0], [27.0, 18.0]]
grow = true
water = true
pressure = 0.0

[water]
level = 20.0
unit_weight = 9810.0

[[supports]]
side = "left"
fix = "x"

[[supports]]
side = "bottom"
fix = "xy"

[[loads]]
side = "top"
traction = [0.0, -1.0e4]

[[loads]]
segment = [[38.66, 5], [30, 20]]
pressure = 1.0e4

[fracture]
method = "sampled_stress"
r0 = 0.1
growth_length = 1.2
max_events = 50

[joints]
friction_angle = 28.0
cohesion = 3.59e3
tensile_strength = 0.0

[contact]
penalty = 0.0
max_iterations = 30

[analysis]
static = true
dynamic = "auto"

[dynamic]
duration = 2.0
time_step = 1.0e-3
beta = 0.25
gamma = 0.5

[output]
dir = "out/slope"
every = 1

[solver]
ksp_type = "preonly"
pc_type = "lu"
ksp_rtol = 1e-8
ksp_monitor = true
ksp_max_it = 200

[[probes]]
name = "crest"
point = [30.0, 20.0]
"""

MINIMAL = """
[scene]
name = "box"
[mesh]
size = 1
[material]
young = 1e6
poisson = 0.25
[domain]
boundary = [[0, 0], [4, 0], [4, 2], [0, 2]]
"""

# Two materials, two bodies touching along y = 2, a hole in the base, and a joint crack.
MULTI = """
[scene]
name = "blocks"
gravity = 0
[mesh]
size = 0.5
[materials.rock]
young = 2e9
poisson = 0.2
unit_weight = 25e3
density = 2550
[materials.soil]
young = 5e7
poisson = 0.35
density = 1800
[[bodies]]
name = "base"
material = "rock"
boundary = [[0, 0], [10, 0], [10, 2], [0, 2]]
holes = [[[1, 0.5], [2, 0.5], [2, 1.5], [1, 1.5]], [[6, 0.5], [7, 0.5], [7, 1.5]]]
[[bodies]]
name = "block"
material = "soil"
boundary = [[2, 2], [2, 4], [4, 4], [4, 2]]
[[cracks]]
points = [[3, 4], [3, 3]]
[[supports]]
body = "base"
[[loads]]
segment = [[0, 4], [10, 4]]
traction = [1e3, 0]
[analysis]
dynamic = "on"
[[probes]]
name = "top"
point = [3, 4]
[[probes]]
name = "inside"
point = [5, 1]
"""


def doc(text: str = FULL) -> dict:
    return tomllib.loads(text)


# --------------------------------------------------------------------------------------------
# Valid scenes
# --------------------------------------------------------------------------------------------


def test_full_scene_parses(tmp_path):
    path = tmp_path / "slope.toml"
    path.write_text(FULL)
    scene = load_scene(path)
    assert scene.path == str(path)
    assert (scene.name, scene.plane, scene.gravity) == ("slope", "strain", 9.81)
    assert scene.mesh == Mesh(0.4, (0.0, 0.0))
    rock = scene.materials["default"]
    assert (rock.young, rock.poisson, rock.unit_weight, rock.density) == (71.82e6, 0.3, 23.6e3, 2405.7)
    assert (rock.tensile_strength, rock.fracture_toughness) == (11.97e3, 9.5e3)
    [body] = scene.bodies
    assert body == Body("domain", "default", ((0.0, 0.0), (60.0, 0.0), (60.0, 5.0), (38.66, 5.0),
                                              (30.0, 20.0), (0.0, 20.0)), ())
    assert all(isinstance(c, float) for p in body.boundary for c in p)
    assert scene.cracks[0].points == ((27.0, 20.0), (27.0, 18.0)) and scene.cracks[0].water
    assert [s.fix for s in scene.supports] == ["x", "xy"]
    assert scene.loads[0].traction == (0.0, -1.0e4) and scene.loads[0].pressure is None
    assert scene.loads[1].selector == Selector(None, ((38.66, 5.0), (30.0, 20.0)), None)
    assert scene.loads[1].pressure == 1.0e4 and scene.loads[1].traction is None
    assert scene.fracture == Fracture("sampled_stress", 0.1, 1.2, 50)
    assert scene.joints == Joints(28.0, 3.59e3, 0.0)
    assert scene.contact == Contact(0.0, 30)
    assert scene.dynamic == Dynamic(2.0, 1.0e-3, 0.25, 0.5)
    assert scene.solver == {"ksp_type": "preonly", "pc_type": "lu", "ksp_rtol": "1e-08",
                            "ksp_monitor": "true", "ksp_max_it": "200"}
    assert scene.probes[0].point == (30.0, 20.0)


def test_defaults_are_filled():
    scene = parse_scene(doc(MINIMAL), "min.toml")
    assert (scene.plane, scene.gravity, scene.mesh.origin) == ("strain", 9.81, (0.0, 0.0))
    assert scene.mesh.size == 1.0 and isinstance(scene.mesh.size, float)
    material = scene.materials["default"]
    assert material.unit_weight == 0.0
    assert material.density is material.tensile_strength is material.fracture_toughness is None
    assert scene.bodies[0].name == "domain" and scene.bodies[0].holes == ()
    assert scene.cracks == scene.supports == scene.loads == scene.probes == ()
    assert scene.water is scene.fracture is None
    assert scene.joints is None and scene.contact is None  # one body, no cracks: no contact
    assert scene.analysis == Analysis(True, "auto")
    assert scene.dynamic == Dynamic(2.0, 1.0e-3, 0.25, 0.5)
    assert scene.output == Output("out/box", 1)
    assert scene.solver == {}


def test_section_defaults_when_they_apply():
    data = doc(MINIMAL)
    data["fracture"] = {}
    data["cracks"] = [{"points": [[1, 2], [1, 1]]}]
    data["analysis"] = {"dynamic": "off"}
    scene = parse_scene(data)
    assert scene.fracture == Fracture("sampled_stress", None, 3.0, 50)
    assert scene.cracks[0].grow and not scene.cracks[0].water and scene.cracks[0].pressure == 0.0
    assert scene.joints == Joints(0.0, 0.0, 0.0) and scene.contact == Contact(0.0, 30)
    assert scene.dynamic is None


def test_crack_water_defaults_to_scene_water():
    data = doc(FULL)
    del data["cracks"][0]["water"]
    assert parse_scene(data).cracks[0].water is True


def test_multi_body_scene():
    scene = parse_scene(doc(MULTI))
    assert list(scene.materials) == ["rock", "soil"]
    assert [(b.name, b.material) for b in scene.bodies] == [("base", "rock"), ("block", "soil")]
    assert len(scene.bodies[0].holes) == 2
    assert scene.contact is not None and scene.dynamic is not None


def test_ring_closing_point_is_dropped_and_orientation_kept():
    data = doc(MINIMAL)
    data["domain"]["boundary"] = [[0, 0], [0, 2], [4, 2], [4, 0], [0, 0]]
    assert parse_scene(data).bodies[0].boundary == ((0.0, 0.0), (0.0, 2.0), (4.0, 2.0), (4.0, 0.0))


@pytest.mark.parametrize("text", [FULL, MINIMAL, MULTI], ids=["full", "minimal", "multi"])
def test_round_trip(text, tmp_path):
    scene = parse_scene(doc(text), "in.toml")
    written = scene_to_toml(scene)
    again = parse_scene(tomllib.loads(written), "again.toml")
    assert again == scene
    assert scene_to_toml(again) == written
    path = tmp_path / "scene.toml"
    path.write_text(written)
    assert load_scene(path) == scene


def test_round_trip_keeps_short_forms():
    assert "[domain]" in scene_to_toml(parse_scene(doc(MINIMAL)))
    assert "[material]" in scene_to_toml(parse_scene(doc(MINIMAL)))
    written = scene_to_toml(parse_scene(doc(MULTI)))
    assert "[[bodies]]" in written and "[materials.rock]" in written


def test_scene_error_format_and_pickle():
    err = SceneError("a.toml", "mesh.size", "must be a number > 0, got -1")
    assert str(err) == "a.toml: mesh.size: must be a number > 0, got -1"
    assert str(SceneError("a.toml", "", "no such scene file")) == "a.toml: no such scene file"
    again = pickle.loads(pickle.dumps(err))
    assert (again.path, again.key, again.message) == (err.path, err.key, err.message)


def test_scene_is_not_hashable():
    with pytest.raises(TypeError):
        hash(parse_scene(doc(MINIMAL)))


# --------------------------------------------------------------------------------------------
# Bad input
# --------------------------------------------------------------------------------------------

DELETE = object()


def mutate(text: str, changes: dict) -> dict:
    """The parsed `text` with 'a.b[1].c' = value changes applied (DELETE removes the key)."""
    data = copy.deepcopy(doc(text))
    for path, value in changes.items():
        parts = path.replace("[", ".[").split(".")
        node = data
        for part in parts[:-1]:
            node = node[int(part[1:-1])] if part.startswith("[") else node.setdefault(part, {})
        last = parts[-1]
        last = int(last[1:-1]) if last.startswith("[") else last
        if value is DELETE:
            del node[last]
        else:
            node[last] = value
    return data


SQUARE = [[0, 0], [1, 0], [1, 1], [0, 1]]

BAD = [
    # (scene text, changes, key, message fragment)
    (FULL, {"scene.nmae": "x"}, "scene.nmae", "unknown key (expected one of: name, plane, gravity)"),
    (FULL, {"scen": {}}, "scen", "unknown key (expected one of: scene, mesh,"),
    (FULL, {"cracks[0].grwo": True}, "cracks[0].grwo", "unknown key"),
    (FULL, {"materials": {"rock": {"young": 1.0, "poisson": 0.2}}}, "materials", "not both"),
    (MULTI, {"materials.rock.yuong": 1}, "materials.rock.yuong", "unknown key"),
    (FULL, {"mesh.size": "big"}, "mesh.size", 'must be a number > 0, got "big" (a string)'),
    (FULL, {"mesh.size": -1}, "mesh.size", "must be a number > 0, got -1"),
    (FULL, {"mesh.size": 0}, "mesh.size", "must be a number > 0"),
    (FULL, {"mesh.size": float("inf")}, "mesh.size", "must be a number > 0, got inf"),
    (FULL, {"mesh.origin": [0, 0, 0]}, "mesh.origin", "must be a point [x, y]"),
    (FULL, {"mesh": 3}, "mesh", "must be a table"),
    (FULL, {"material.young": True}, "material.young", "got true (a boolean)"),
    (FULL, {"scene.name": DELETE}, "scene.name", "required key is missing"),
    (FULL, {"scene.name": "a/b"}, "scene.name", "names the output files"),
    (FULL, {"scene": DELETE}, "scene", "required section [scene] is missing"),
    (FULL, {"mesh.size": DELETE}, "mesh.size", "required"),
    (FULL, {"mesh": DELETE}, "mesh", "required section [mesh]"),
    (FULL, {"material": DELETE}, "material", "[material] table or [materials.NAME]"),
    (FULL, {"domain": DELETE}, "domain", "[domain] table or [[bodies]]"),
    (FULL, {"bodies": [{"boundary": SQUARE}]}, "bodies", "not both"),
    (MULTI, {"materials": {}}, "materials", "at least one"),
    (MULTI, {"bodies": []}, "bodies", "at least one"),
    (FULL, {"material.young": 0}, "material.young", "must be a number > 0, got 0"),
    (FULL, {"material.young": DELETE}, "material.young", "required"),
    (FULL, {"material.poisson": 0.5}, "material.poisson", ">= 0 and < 0.5, got 0.5"),
    (FULL, {"material.poisson": -0.1}, "material.poisson", ">= 0 and < 0.5"),
    (FULL, {"material.unit_weight": -1}, "material.unit_weight", ">= 0"),
    (FULL, {"material.density": -1}, "material.density", "> 0"),
    (FULL, {"material.tensile_strength": -1}, "material.tensile_strength", ">= 0"),
    (FULL, {"material.fracture_toughness": -1}, "material.fracture_toughness", ">= 0"),
    (FULL, {"scene.plane": "plain"}, "scene.plane", 'must be one of "strain", "stress"'),
    (FULL, {"scene.gravity": -9.81}, "scene.gravity", ">= 0"),
    (FULL, {"supports[1].fix": "z"}, "supports[1].fix", 'must be one of "x", "y", "xy"'),
    (FULL, {"supports[0].side": "middle"}, "supports[0].side", '"left", "right", "bottom", "top"'),
    (FULL, {"supports[0].side": DELETE}, "supports[0]", "exactly one of side, segment, body; got none"),
    (FULL, {"supports[0].body": "domain"}, "supports[0]", "got side and body"),
    (FULL, {"supports[0].body": "rock", "supports[0].side": DELETE}, "supports[0].body", "one of"),
    (FULL, {"loads[0].traction": DELETE}, "loads[0]", "traction = [tx, ty] or pressure = p, got neither"),
    (FULL, {"loads[0].pressure": 1.0}, "loads[0]", "got both"),
    (FULL, {"loads[0].traction": [1, "a"]}, "loads[0].traction", "point [x, y]"),
    (FULL, {"loads[1].segment": [[1, 1], [1, 1]]}, "loads[1].segment", "two distinct end points"),
    (MULTI, {"bodies[1].material": "clay"}, "bodies[1].material", '"rock", "soil"'),
    (MULTI, {"bodies[1].material": DELETE}, "bodies[1].material", "several materials"),
    (MULTI, {"bodies[1].name": "base"}, "bodies[1].name", 'duplicate body name "base"'),
    (MULTI, {"probes[1].name": "top"}, "probes[1].name", 'duplicate probe name "top"'),
    (FULL, {"output.every": 0}, "output.every", "integer >= 1, got 0"),
    (FULL, {"output.every": 1.5}, "output.every", "integer >= 1"),
    (FULL, {"fracture.max_events": -1}, "fracture.max_events", "integer >= 0, got -1"),
    (FULL, {"fracture.method": "j_integral"}, "fracture.method", '"sampled_stress", "interaction_integral"'),
    (FULL, {"fracture.r0": 0}, "fracture.r0", "> 0"),
    (FULL, {"fracture.growth_length": -1}, "fracture.growth_length", "> 0"),
    (FULL, {"joints.friction_angle": -5}, "joints.friction_angle", ">= 0 and < 90"),
    (FULL, {"joints.cohesion": -1}, "joints.cohesion", ">= 0"),
    (FULL, {"joints.tensile_strength": -1}, "joints.tensile_strength", ">= 0"),
    (FULL, {"contact.penalty": -1}, "contact.penalty", ">= 0"),
    (FULL, {"contact.max_iterations": 0}, "contact.max_iterations", ">= 1"),
    (FULL, {"dynamic.duration": 0}, "dynamic.duration", "> 0"),
    (FULL, {"dynamic.time_step": -1e-3}, "dynamic.time_step", "> 0"),
    (FULL, {"dynamic.beta": 0}, "dynamic.beta", "> 0"),
    (FULL, {"dynamic.gamma": 0}, "dynamic.gamma", "> 0"),
    (FULL, {"analysis.dynamic": "maybe"}, "analysis.dynamic", '"off", "auto", "on"'),
    (FULL, {"analysis.static": "yes"}, "analysis.static", "true or false"),
    (FULL, {"scene.gravity": 0, "analysis.dynamic": "on", "material.density": DELETE},
     "material.density", "required when gravity = 0"),
    (MULTI, {"materials.soil.density": DELETE}, "materials.soil.density", "required when gravity = 0"),
    (FULL, {"water": DELETE}, "cracks[0].water", "needs a [water] section"),
    (FULL, {"water.level": DELETE}, "water.level", "required"),
    (FULL, {"cracks": {"points": [[1, 1], [2, 2]]}}, "cracks", "array of tables ([[cracks]])"),
    (FULL, {"solver.-ksp_type": "cg"}, "solver.-ksp_type", "without the leading dash"),
    (FULL, {"solver.ksp_type": {"a": 1}}, "solver.ksp_type", "string, number or boolean"),
    (FULL, {"output.dir": ""}, "output.dir", "non-empty string"),
    # geometry
    (FULL, {"domain.boundary": [[0, 0], [1, 0]]}, "domain.boundary", "at least 3 distinct points, got 2"),
    (FULL, {"domain.boundary": [[0, 0], [1, 0], [0, 0], [1, 0]]}, "domain.boundary", "at least 3 distinct"),
    (FULL, {"domain.boundary": [[0, 0], [1, 0], [2, 0]]}, "domain.boundary", "zero area"),
    (FULL, {"domain.boundary": [[0, 0], [60, 20], [60, 0], [0, 20]]}, "domain.boundary", "intersects itself"),
    (FULL, {"domain.boundary": [[0, 0], [1, "x"], [1, 1]]}, "domain.boundary[1]", "point [x, y]"),
    (FULL, {"domain.boundary": 5}, "domain.boundary", "array of points"),
    (FULL, {"domain.holes": [[[1, 1], [2, 1], [2, 2]], [[59, 19], [61, 19], [61, 21]]]},
     "domain.holes[1]", "not inside the boundary"),
    (FULL, {"domain.holes": [[[1, 1], [3, 1], [3, 3]], [[2, 1], [4, 1], [4, 3]]]},
     "domain.holes[1]", "overlaps holes[0]"),
    (FULL, {"domain.holes": [[[1, 1], [2, 1], [1, 1]]]}, "domain.holes[0]", "at least 3 distinct"),
    (MULTI, {"bodies[0].holes[1]": [[6, 0.5], [7, 1.5], [7, 0.5], [6, 1.5]]},
     "bodies[0].holes[1]", "intersects itself"),
    (MULTI, {"bodies[1].boundary": [[2, 1], [2, 4], [4, 4], [4, 1]]}, "bodies[1].boundary",
     'overlaps body "base"'),
    (FULL, {"cracks[0].points": [[27, 20]]}, "cracks[0].points", "at least 2 points, got 1"),
    (FULL, {"cracks[0].points": [[27, 20], [27, 18], [27, 18]]}, "cracks[0].points", "zero-length"),
    (FULL, {"cracks[0].points": [[70, 20], [70, 18]]}, "cracks[0].points", "outside every body"),
    (FULL, {"cracks[0].points": [[0, 0], [10, 0]]}, "cracks[0].points", "outside every body"),
    (FULL, {"probes[0].point": [50, 20]}, "probes[0].point", "outside every body"),
    (MULTI, {"probes[1].point": [1.5, 1]}, "probes[1].point", "outside every body"),  # in a hole
    (FULL, {"supports[0].side": DELETE, "supports[0].segment": [[0, 30], [10, 30]]},
     "supports[0].segment", "matches no boundary segment"),
    (FULL, {"loads[1].segment": [[0, 0.5], [10, 0.5]]}, "loads[1].segment", "matches no boundary segment"),
    (MINIMAL, {"domain.boundary": [[0, 1], [1, 0], [2, 1], [1, 2]],
               "supports": [{"side": "left"}]}, "supports[0].side", "matches no boundary edge"),
]


@pytest.mark.parametrize("text, changes, key, fragment", BAD, ids=[f"{i}-{c[2]}" for i, c in enumerate(BAD)])
def test_bad_input(text, changes, key, fragment):
    with pytest.raises(SceneError) as caught:
        parse_scene(mutate(text, changes), "bad.toml")
    err = caught.value
    assert (err.path, err.key) == ("bad.toml", key), str(err)
    assert fragment in err.message, str(err)
    assert str(err) == f"bad.toml: {key}: {err.message}"


def test_mesh_size_message_exactly():
    with pytest.raises(SceneError, match=r"^s\.toml: mesh\.size: must be a number > 0, got -1$"):
        parse_scene(mutate(FULL, {"mesh.size": -1}), "s.toml")


def test_toml_syntax_error(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text('[scene]\nname = "x"\nplane = = 1\n')
    with pytest.raises(SceneError) as caught:
        load_scene(path)
    assert caught.value.key == ""
    assert "TOML syntax error at line 3, column" in caught.value.message
    assert str(caught.value).startswith(f"{path}: TOML syntax error")


def test_missing_and_unreadable_files(tmp_path):
    with pytest.raises(SceneError, match="no such scene file") as caught:
        load_scene(tmp_path / "nope.toml")
    assert caught.value.key == ""
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path)
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"\xff\xfe\x00")
    with pytest.raises(SceneError, match="UTF-8"):
        load_scene(binary)


def test_ints_accepted_where_floats_are_wanted():
    scene = parse_scene(mutate(MINIMAL, {"material.young": 1000000, "scene.gravity": 10}))
    assert scene.materials["default"].young == 1e6 and isinstance(scene.gravity, float)


# --------------------------------------------------------------------------------------------
# Selectors
# --------------------------------------------------------------------------------------------

# An L-shaped body (clockwise, to check orientation is kept) with a square hole, and a block.
L_SHAPE = [[0, 0], [0, 3], [2, 3], [2, 1], [4, 1], [4, 0]]
HOLE = [[0.5, 0.25], [1.5, 0.25], [1.5, 0.75], [0.5, 0.75]]
BLOCK = [[2, 1], [4, 1], [4, 2], [2, 2]]


def selector_scene() -> Scene:
    return parse_scene({
        "scene": {"name": "sel"}, "mesh": {"size": 0.5},
        "material": {"young": 1e6, "poisson": 0.3},
        "bodies": [{"name": "l", "boundary": L_SHAPE, "holes": [HOLE]},
                   {"name": "block", "boundary": BLOCK}],
    })


def rows(array: np.ndarray) -> set[tuple[float, ...]]:
    return {tuple(float(v) for v in row) for row in array}


def test_boundary_segments():
    segments = boundary_segments(selector_scene())
    assert segments.shape == (6 + 4 + 4, 6)
    assert rows(segments[:6]) == {(0, 0, *L_SHAPE[i], *L_SHAPE[(i + 1) % 6]) for i in range(6)}
    assert set(segments[:, 1][segments[:, 0] == 0]) == {0.0, 1.0}
    assert np.all(segments[10:, 0] == 1)


def test_select_side():
    scene = selector_scene()
    assert rows(select_segments(scene, Selector("left", None, None))) == {(0, 0, 0, 0, 0, 3)}
    assert rows(select_segments(scene, Selector("bottom", None, None))) == {(0, 0, 4, 0, 0, 0)}
    assert rows(select_segments(scene, Selector("top", None, None))) == {(0, 0, 0, 3, 2, 3)}
    right = select_segments(scene, Selector("right", None, None))
    assert rows(right) == {(0, 0, 4, 1, 4, 0), (1, 0, 4, 1, 4, 2)}  # both bodies


def test_select_segment_clips_and_keeps_orientation():
    scene = selector_scene()
    picked = select_segments(scene, Selector(None, ((1.0, 0.0), (3.0, 0.0)), None))
    assert rows(picked) == {(0, 0, 3, 0, 1, 0)}  # the clockwise bottom edge runs from x = 4 to 0
    reversed_ = select_segments(scene, Selector(None, ((3.0, 0.0), (1.0, 0.0)), None))
    assert rows(reversed_) == rows(picked)
    # y = 1 holds an edge of each body, both running (2,1)->(4,1): the L's step and the block's base.
    step = select_segments(scene, Selector(None, ((3.0, 1.0), (10.0, 1.0)), None))
    assert rows(step) == {(0, 0, 3, 1, 4, 1), (1, 0, 3, 1, 4, 1)}
    assert len(select_segments(scene, Selector(None, ((5.0, 0.0), (6.0, 0.0)), None))) == 0
    assert len(select_segments(scene, Selector(None, ((0.0, 0.0), (4.0, 3.0)), None))) == 0


def test_select_segment_tolerance():
    scene = selector_scene()
    off = Selector(None, ((0.0, 1e-6), (4.0, 1e-6)), None)
    assert len(select_segments(scene, off)) == 0
    assert rows(select_segments(scene, off, tol=1e-5)) == {(0, 0, 4, 0, 0, 0)}
    touching = Selector(None, ((4.0, 0.0), (5.0, 0.0)), None)  # shares only an end point
    assert len(select_segments(scene, touching)) == 0


def test_select_body():
    scene = selector_scene()
    l_rows = select_segments(scene, Selector(None, None, "l"))
    assert l_rows.shape == (10, 6) and set(l_rows[:, 1]) == {0.0, 1.0}
    assert select_segments(scene, Selector(None, None, "block")).shape == (4, 6)
    with pytest.raises(ValueError):
        select_segments(scene, Selector(None, None, "nope"))

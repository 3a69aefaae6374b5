"""Outside checks, fifth pass: the scene contract from the outside.

- Every key pmm accepts is documented: a misspelt key in each table is refused (exit 2, one
  line, the file and the key path) with the list of the keys it expected, and each of those
  is a row of that table's section of docs/scene.md; every row of those tables is accepted
  (the two lists are the same).
- The keys of SCENE.md's contract table are among them.
- Refusals the earlier passes did not try: each exits 2 with one line naming the file and the
  key path, no traceback, nothing written.
"""

from __future__ import annotations

import re

import pytest

from runner import ROOT, run_cli

pytest.importorskip("petsc4py")

DOCS = (ROOT / "docs" / "scene.md").read_text()

#: a scene with one of every table (one body), and one with several bodies
ONE = """[scene]
name = "k"
[mesh]
size = 1.0
[material]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
tensile_strength = 1.0e4
[domain]
boundary = [[0, 0], [10, 0], [10, 5], [0, 5]]
[[cracks]]
points = [[5.0, 5.0], [5.0, 3.0]]
[cracks.joints]
friction_angle = 10.0
[water]
level = 5.0
[[supports]]
side = "bottom"
[[loads]]
side = "top"
pressure = 1.0e3
[fracture]
max_events = 1
[joints]
friction_angle = 20.0
[contact]
max_iterations = 30
[analysis]
dynamic = "off"
[dynamic]
duration = 1.0
[output]
every = 1
[[probes]]
name = "p"
point = [1.0, 1.0]
[run]
ranks = 1
"""

MANY = """[scene]
name = "k"
[mesh]
size = 0.5
[materials.rock]
young = 1.0e7
poisson = 0.3
unit_weight = 2.0e4
[[bodies]]
name = "base"
material = "rock"
boundary = [[0, 0], [4, 0], [4, 1], [0, 1]]
[[bodies]]
name = "block"
material = "rock"
boundary = [[1, 1], [2, 1], [2, 2], [1, 2]]
[[interfaces]]
bodies = ["base", "block"]
friction_angle = 30.0
[[supports]]
body = "base"
[analysis]
dynamic = "off"
"""

#: (the table's header in the scene, its key path, the docs section's heading)
TABLES = [
    (ONE, "[scene]", "scene", "## `[scene]`"),
    (ONE, "[mesh]", "mesh", "## `[mesh]`"),
    (ONE, "[material]", "material", "## `[material]`"),
    (MANY, "[materials.rock]", "materials.rock", "## `[material]`"),
    (ONE, "[domain]", "domain", "## `[domain]`"),
    (MANY, "[[bodies]]", "bodies[0]", "## `[domain]`"),
    (ONE, "[[cracks]]", "cracks[0]", "## `[[cracks]]`"),
    (ONE, "[cracks.joints]", "cracks[0].joints", "## `[joints]`"),
    (ONE, "[water]", "water", "## `[water]`"),
    (ONE, "[[supports]]", "supports[0]", "## `[[supports]]`"),
    (ONE, "[[loads]]", "loads[0]", "## `[[loads]]`"),
    (ONE, "[fracture]", "fracture", "## `[fracture]`"),
    (ONE, "[joints]", "joints", "## `[joints]`"),
    (MANY, "[[interfaces]]", "interfaces[0]", "## `[[interfaces]]`"),
    (ONE, "[contact]", "contact", "## `[contact]`"),
    (ONE, "[analysis]", "analysis", "## `[analysis]`"),
    (ONE, "[dynamic]", "dynamic", "## `[dynamic]`"),
    (ONE, "[output]", "output", "## `[output]`"),
    (ONE, "[[probes]]", "probes[0]", "## `[[probes]]`"),
    (ONE, "[run]", "run", "## The resolved scene"),
]

def section(heading: str) -> str:
    start = DOCS.index(heading)
    end = DOCS.find("\n## ", start + 1)
    return DOCS[start:end]


def documented_keys(heading: str) -> set[str]:
    """The first column of the tables of a section: `key`, or `side` / `segment` / `body`."""
    keys = set()
    for line in section(heading).splitlines():
        m = re.match(r"\|\s*((?:`[a-z_0-9]+`[\s,/]*)+)\|", line)
        if m:
            keys |= set(re.findall(r"`([a-z_0-9]+)`", m.group(1)))
    return keys


def refused(tmp_path, text: str, name: str = "k") -> str:
    """The one line of a refused scene (exit 2, no traceback, nothing written)."""
    (tmp_path / f"{name}.toml").write_text(text)
    done = run_cli([f"{name}.toml", "--out", f"out_{name}", "--check"], tmp_path)
    assert done.returncode == 2, done.stdout[-500:] + done.stderr[-1500:]
    lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "Traceback" not in done.stderr, done.stderr
    assert not (tmp_path / f"out_{name}").exists()
    return lines[0]


def test_the_two_base_scenes_are_valid(tmp_path):
    for i, text in enumerate((ONE, MANY)):
        (tmp_path / f"s{i}.toml").write_text(text)
        done = run_cli([f"s{i}.toml", "--check"], tmp_path)
        assert done.returncode == 0, done.stderr[-1500:]


@pytest.mark.parametrize("base,header,path,heading", TABLES,
                         ids=[t[2] for t in TABLES])
def test_every_accepted_key_is_documented_in_its_table(tmp_path, base, header, path, heading):
    text = base.replace(header + "\n", header + "\nbogus_key = 1\n", 1)
    line = refused(tmp_path, text)
    assert line.startswith("pmm: error: k.toml: ") or line.startswith("k.toml: ")
    assert f"{path}.bogus_key: unknown key (expected one of: " in line
    expected = set(line.split("expected one of: ")[1].rstrip(")").split(", "))
    documented = documented_keys(heading)
    assert expected <= documented, \
        f"accepted but not in its docs table: {sorted(expected - documented)}"
    if path in ("material", "materials.rock", "domain", "bodies[0]", "cracks[0].joints"):
        return                       # their sections document more than one form
    assert documented <= expected, f"documented but refused: {sorted(documented - expected)}"


def test_the_contract_s_keys_are_all_accepted():
    """SCENE.md's keys (a copy of its table of keys, version 1)."""
    contract = {
        "[scene]": {"name", "plane", "gravity"}, "[mesh]": {"size", "origin"},
        "[water]": {"level", "unit_weight"}, "[fracture]": {"method", "r0", "growth_length",
                                                            "max_events"},
        "[joints]": {"friction_angle", "cohesion", "tensile_strength"},
        "[contact]": {"penalty", "max_iterations"}, "[analysis]": {"static", "dynamic"},
        "[dynamic]": {"duration", "time_step", "beta", "gamma"}, "[output]": {"dir", "every"},
        "[[probes]]": {"name", "point"},
        "[[cracks]]": {"points", "grow", "water", "pressure"},
    }
    for table, keys in contract.items():
        assert keys <= documented_keys(f"## `{table}`"), table


REFUSALS = [
    ("[water]\nlevel = 5.0\n", "[water]\nlevel = 5.0\nincrements = 3\n", "water.increments"),
    ("[water]\nlevel = 5.0\n", "[water]\nlevel = 5.0\nstart_level = 6.0\nincrements = 2\n",
     "water.start_level"),
    ("[water]\nlevel = 5.0\n", "[water]\nlevel = 5.0\nexit = \"dry\"\n", "water.exit"),
    ('name = "p"\npoint = [1.0, 1.0]\n', 'name = "p"\npoint = [11.0, 1.0]\n', "probes[0].point"),
    ('name = "p"\npoint = [1.0, 1.0]\n',
     'name = "p"\npoint = [1.0, 1.0]\n[[probes]]\nname = "p"\npoint = [2.0, 1.0]\n',
     "probes[1].name"),
    ('side = "top"\npressure = 1.0e3\n', 'side = "top"\npressure = 1.0e3\ntraction = [0, 1]\n',
     "loads[0]"),
    ('side = "bottom"\n', 'side = "bottom"\nfix = "z"\n', "supports[0].fix"),
    ('side = "bottom"\n', 'segment = [[0, 0], [0, 0]]\n', "supports[0].segment"),
    ("[cracks.joints]\nfriction_angle = 10.0\n", "[cracks.joints]\nfriction_angle = 90.0\n",
     "cracks[0].joints.friction_angle"),
    ("points = [[5.0, 5.0], [5.0, 3.0]]\n", "points = [[5.0, 5.0], [5.0, 3.0], [5.0, 3.0]]\n"
     "pressure = nan\n", "cracks[0]"),
    ("[output]\nevery = 1\n", "[output]\nevery = 0\n", "output.every"),
    ("[fracture]\nmax_events = 1\n", "[fracture]\nmax_events = -1\n", "fracture.max_events"),
    ("[fracture]\nmax_events = 1\n", "[fracture]\nmethod = \"J_integral\"\n", "fracture.method"),
    ('[analysis]\ndynamic = "off"\n', '[analysis]\ndynamic = "maybe"\n', "analysis.dynamic"),
    ("[dynamic]\nduration = 1.0\n", "[dynamic]\nduration = 1.0\nbeta = 0.2\n", "dynamic.beta"),
    ("[scene]\n", "[scene]\nunits = \"mm\"\n", "scene.units"),
    ("[mesh]\nsize = 1.0\n", "[mesh]\nsize = 1.0\norigin = [0.0]\n", "mesh.origin"),
    ("tensile_strength = 1.0e4\n", "tensile_strength = -1.0\n", "material.tensile_strength"),
]


@pytest.mark.parametrize("old,new,path", REFUSALS, ids=[r[2] for r in REFUSALS])
def test_more_refusals_name_the_key(tmp_path, old, new, path):
    assert old in ONE
    line = refused(tmp_path, ONE.replace(old, new, 1))
    assert "k.toml: " in line and path in line


def test_a_second_materials_body_without_a_material_is_refused(tmp_path):
    """Several materials: a body must name one."""
    text = MANY.replace("[[bodies]]\nname = \"base\"\nmaterial = \"rock\"\n",
                        "[[bodies]]\nname = \"base\"\n").replace(
        "[[supports]]", "[materials.soil]\nyoung = 1.0e6\npoisson = 0.3\n[[supports]]")
    line = refused(tmp_path, text)
    assert "bodies[0].material" in line


def test_interfaces_with_a_body_named_twice_or_unknown_are_refused(tmp_path):
    line = refused(tmp_path, MANY.replace('bodies = ["base", "block"]', 'bodies = ["base", "base"]'))
    assert "interfaces[0].bodies" in line
    line = refused(tmp_path, MANY.replace('bodies = ["base", "block"]', 'bodies = ["base", "blok"]'))
    assert "interfaces[0].bodies" in line and "blok" in line


def test_the_resolved_scene_runs_to_the_same_answer_and_resolves_to_itself(tmp_path):
    """test_outside5_materials' two plates with a crack's own joint law and an interface
    entry: OUT/scene.toml run again gives the same tips and events, and resolves to the
    same text but for [run] out."""
    import json

    from test_outside5_materials import SCENE

    text = SCENE.replace("pressure = 1.0e5\n", "pressure = 1.0e5\njoints = { friction_angle = 15.0 }\n",
                         1).replace("[[supports]]", '[[interfaces]]\nbodies = ["a", "b"]\n'
                                    "cohesion = 1.0e3\n[[supports]]", 1)
    (tmp_path / "m.toml").write_text(text)
    assert run_cli(["m.toml", "--out", "one", "--quiet"], tmp_path).returncode == 0
    (tmp_path / "again.toml").write_text((tmp_path / "one" / "scene.toml").read_text())
    assert run_cli(["again.toml", "--out", "two", "--quiet"], tmp_path).returncode == 0
    first, second = ((tmp_path / d / "scene.toml").read_text() for d in ("one", "two"))
    assert "[cracks.joints]" in first and "[[interfaces]]" in first
    assert "friction_angle = 15.0" in first and "cohesion = 1000.0" in first
    strip = lambda t: re.sub(r'\nout = "[^"]*"', "", t)  # noqa: E731
    assert strip(first) == strip(second)
    s1, s2 = (json.loads((tmp_path / d / "summary.json").read_text()) for d in ("one", "two"))
    assert s1["tips"] == s2["tips"] and s1["events"] == s2["events"]

"""pmm's phases are PETSc log stages and events (what -log_view shows)."""

from __future__ import annotations

import pytest
from petsc4py import PETSc

from pmm.profiling import PHASES, phase


def count(name: str) -> int:
    """How often the phase's event ran (in the phase's own stage, where it always runs)."""
    stage = PETSc.Log.Stage(f"pmm {name}")
    return PETSc.Log.Event(f"pmm_{name}").getPerfInfo(stage=stage.id)["count"]


def test_phases_are_counted_as_events_and_stages():
    PETSc.Log.begin()
    before = {name: count(name) for name in PHASES}

    @phase("output")
    def write():
        with phase("criterion"):
            return 3

    assert write() == 3 and write() == 3
    with phase("geometry"):
        pass
    assert count("output") == before["output"] + 2
    assert count("criterion") == before["criterion"] + 2
    assert count("geometry") == before["geometry"] + 1
    assert PETSc.Log.Stage("pmm output").getName() == "pmm output"


def test_assembly_is_a_phase(tmp_path):
    import numpy as np

    from pmm.discretize import discretize
    from pmm.static_assembly import assemble_static
    from pmm.problem import Dirichlet, MaterialData, Problem, body_polygon
    PETSc.Log.begin()
    problem = Problem(h=0.5, bodies=[body_polygon([(0, 0), (2, 0), (2, 2), (0, 2)])],
                      body_material=np.array([0]), materials=[MaterialData(1e7, 0.3, 2e4)],
                      dirichlet=[Dirichlet(np.array([[0.0, 0.0, 0.0, 0.0, 2.0, 0.0]]), "xy")])
    before = count("assembly")
    assemble_static(problem, discretize(problem), PETSc.COMM_SELF).destroy()
    assert count("assembly") == before + 1


def test_unknown_phase_is_refused():
    with pytest.raises(ValueError, match="unknown phase"):
        phase("meshing")

"""What every pmm process loads counts in full on every rank (docs/scaling.md, the start
floor): a run's modules leave out what it does not need, and the VTU writer's attribute quoting
equals xml.sax's without loading it (xml.sax pulls urllib, http, email and ssl in)."""

from __future__ import annotations

import json
import subprocess
import sys
from xml.sax.saxutils import quoteattr as sax_quoteattr

import pytest

from pmm.io.vtk import quoteattr

#: not loaded by a run's imports (the command line's, before a scene is read)
NOT_LOADED = ("xml.sax", "urllib.request", "http.client", "ssl", "email", "scipy.spatial",
              "scipy.optimize", "pyvista", "meshio", "matplotlib")


def test_a_run_does_not_load_what_it_does_not_need():
    code = "import json, sys; from pmm import analysis, cli; print(json.dumps(sorted(sys.modules)))"
    loaded = set(json.loads(subprocess.run([sys.executable, "-c", code], check=True,
                                           capture_output=True, text=True).stdout))
    assert "pmm.analysis" in loaded and "petsc4py.PETSc" in loaded
    assert not loaded & set(NOT_LOADED)


@pytest.mark.parametrize("text", ["stress", "a&b<c>", 'say "x"', "it's", "both ' and \"",
                                  "tab\there\nline\r", "", "ü/ñ"])
def test_quoteattr_equals_xml_sax(text):
    assert quoteattr(text) == sax_quoteattr(text)

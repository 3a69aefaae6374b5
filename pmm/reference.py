"""The scene reference (docs/scene.md) as shipped with the package.

There is one source, docs/scene.md. A built package carries a copy as pmm/docs/scene.md (the
build step in setup.py puts it there); a source checkout reads docs/scene.md itself.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[1] / "docs" / "scene.md"


def scene_reference() -> str:
    """The text of the scene reference."""
    shipped = resources.files("pmm") / "docs" / "scene.md"
    if shipped.is_file():
        return shipped.read_text(encoding="utf-8")
    return SOURCE.read_text(encoding="utf-8")

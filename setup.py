"""Build step: ship docs/scene.md, the scene reference, inside the package as pmm/docs/scene.md,
so that `python -m pmm --scene-reference` prints it from any installation. The metadata is in
pyproject.toml."""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

REFERENCE = Path(__file__).parent / "docs" / "scene.md"


class BuildWithReference(build_py):
    def run(self):
        super().run()
        target = Path(self.build_lib) / "pmm" / "docs" / "scene.md"
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(REFERENCE, target)


setup(cmdclass={"build_py": BuildWithReference})

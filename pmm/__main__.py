"""python -m pmm SCENE.toml: see pmm.cli."""

import sys

from .cli import main

sys.exit(main())

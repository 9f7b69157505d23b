"""Prints the requirements of pyproject.toml's base dependencies and the named extras.

The Makefile installs them before building, so ``maturin develop`` finds everything in place.
"""

from __future__ import annotations

import sys
from pathlib import Path

try:
    import tomllib  # novermin (the fallback below covers 3.8 to 3.10)
except ModuleNotFoundError:  # Python < 3.11: maturin, installed first, brings tomli
    import tomli as tomllib

project = tomllib.loads(Path(__file__).parent.parent.joinpath("pyproject.toml").read_text())[
    "project"
]
requirements = list(project["dependencies"])
for extra in sys.argv[1:]:
    requirements += project["optional-dependencies"][extra]
print(" ".join(dict.fromkeys(r.replace(" ", "") for r in requirements)))

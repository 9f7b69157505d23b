"""``_core.pyi`` must describe the compiled module exactly (mypy's stubtest), and hold
signatures only: the Rust ``///`` docs are the one copy of every docstring (``help()`` and
``__doc__`` read them from the compiled module), so the two cannot drift apart."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import octopath

STUB = Path(octopath.__file__).with_name("_core.pyi")


def test_stubs_match_the_extension_module():
    pytest.importorskip("mypy")
    out = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "octopath._core", "--ignore-disjoint-bases"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert out.returncode == 0, out.stdout + out.stderr


def test_the_stub_holds_no_docstrings():
    tree = ast.parse(STUB.read_text())
    documented = [
        node.name
        for node in ast.walk(tree)
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)) and ast.get_docstring(node)
    ]
    assert documented == [], f"docstrings belong in the Rust sources: {documented}"


def test_every_public_object_is_documented_in_rust():
    from octopath import _core

    missing = []
    for name in _core.__all__ if hasattr(_core, "__all__") else dir(_core):
        if name.startswith("_"):
            continue
        obj = getattr(_core, name)
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if isinstance(obj, type) and not issubclass(obj, BaseException):
            for attr, member in vars(obj).items():
                if not attr.startswith("_") and not (getattr(member, "__doc__", "") or "").strip():
                    missing.append(f"{name}.{attr}")
    assert missing == [], f"no Rust doc comment: {missing}"

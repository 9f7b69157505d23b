"""The ``octopath`` command as a user runs it."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import octopath


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "octopath.cli", *args], capture_output=True, text=True, check=False
    )


def test_version_and_help():
    out = run("--version")
    assert out.returncode == 0 and out.stdout.strip() == f"octopath {octopath.__version__}"
    helptext = run("--help")
    assert helptext.returncode == 0 and "demo" in helptext.stdout
    assert run().returncode == 2


def test_demo_writes_its_png_and_matches_the_closed_form(tmp_path: Path):
    out = run("demo", "--out", str(tmp_path))
    assert out.returncode == 0, out.stderr
    png = tmp_path / "kinematics.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size > 10_000
    errors = [float(e) for e in re.findall(r"end error ([0-9.e+-]+) m", out.stdout)]
    assert len(errors) == 2 and max(errors) < 1e-9

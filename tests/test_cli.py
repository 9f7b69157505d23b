"""The ``octopath`` command as a user runs it."""

from __future__ import annotations

import subprocess
import sys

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

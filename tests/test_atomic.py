"""``write_atomic`` leaves a file's old content or its whole new one, never a mix, however the
writing process dies: killed between the write and the rename, or at any moment of a stream
of rewrites."""

from __future__ import annotations

import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SIZE = 1 << 22  # 4 MiB: a write takes long enough to be caught half-way

WRITER = f"""
import os, sys
from pathlib import Path
from octopath.atomic import write_atomic

path, mode = Path(sys.argv[1]), sys.argv[2]
if mode in ("bytes", "callable"):  # die between the write and the rename
    os.replace = lambda src, dst: os.kill(os.getpid(), 9)
    new = b"B" * {SIZE}
    write_atomic(path, new if mode == "bytes" else (lambda tmp: tmp.write_bytes(new)))
else:  # rewrite forever, alternating contents, until killed
    print("ready", flush=True)
    k = 0
    while True:
        write_atomic(path, (b"A" if k % 2 else b"B") * {SIZE})
        k += 1
"""


def _start(path: Path, mode: str) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", WRITER, str(path), mode],
                            stdout=subprocess.PIPE, text=True)  # fmt: skip


@pytest.mark.parametrize("mode", ["bytes", "callable"])
def test_killed_before_the_rename_leaves_the_old_file(tmp_path: Path, mode: str):
    path = tmp_path / "summary.json"
    path.write_bytes(b"A" * SIZE)
    proc = _start(path, mode)
    assert proc.wait(timeout=120) == -signal.SIGKILL
    assert path.read_bytes() == b"A" * SIZE
    left = [p.name for p in tmp_path.iterdir() if p != path]
    assert left and all(n.startswith(".summary.") for n in left)  # the torn temporary only


def test_killed_at_any_moment_leaves_old_or_new_never_a_mix(tmp_path: Path):
    path = tmp_path / "checkpoint.pt"
    path.write_bytes(b"A" * SIZE)
    rng = random.Random(16)
    for _ in range(4):
        proc = _start(path, "loop")
        assert proc.stdout is not None and proc.stdout.readline().strip() == "ready"
        time.sleep(rng.uniform(0.0, 0.15))
        proc.kill()
        proc.wait(timeout=60)
        data = path.read_bytes()
        assert len(data) == SIZE and data in (b"A" * SIZE, b"B" * SIZE)

"""One way to write a file that a resume depends on: :func:`write_atomic`.

The data go to a temporary file beside the target, are flushed to disk, and the temporary
file is renamed over the target, so a reader (or a resumed run) sees either the old file or
the whole new one, never a torn one (POSIX ``rename`` is atomic within a file system).
"""

from __future__ import annotations

import os
from pathlib import Path


def write_atomic(path: str | os.PathLike[str], data: bytes | str) -> Path:
    """Writes ``data`` (text is UTF-8) to ``path`` atomically; creates the parent folder.
    Returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    raw = data.encode() if isinstance(data, str) else data
    try:
        with open(tmp, "wb") as f:
            f.write(raw)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path

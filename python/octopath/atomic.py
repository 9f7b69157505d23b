"""One way to write a file that a resume depends on: :func:`write_atomic`.

The data go to a temporary file beside the target, are flushed to disk, and the temporary
file is renamed over the target, so a reader (or a resumed run) sees either the old file or
the whole new one, never a torn one (POSIX ``rename`` is atomic within a file system). A
process killed before the rename leaves the old file and a hidden temporary one, which the
next write of the same file from the same process id replaces.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable, Union

Content = Union[bytes, str, Callable[[Path], object]]
"""What :func:`write_atomic` writes: bytes, text (UTF-8), or a function that writes the file
at the path it is given (``torch.save``, ``Figure.savefig``, ``onnx.save``, ...)."""


def write_atomic(path: str | os.PathLike[str], data: Content) -> Path:
    """Writes ``data`` to ``path`` atomically; creates the parent folder. Returns the path.

    The temporary file keeps the target's suffix (``.report.1234.tmp.png``), so writers that
    pick a format by the file name pick the right one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        if callable(data):
            data(tmp)
            with open(tmp, "rb+") as f:
                os.fsync(f.fileno())
        else:
            with open(tmp, "wb") as f:
                f.write(data.encode() if isinstance(data, str) else data)
                f.flush()
                os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path

"""Checks a recording's files before they are trusted: every problem is a
:class:`octopath.FormatError` naming the file (and frame), never a third-party exception."""

from __future__ import annotations

import hashlib
import math
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from octopath.errors import FormatError


@contextmanager
def reading(where: str | Path) -> Iterator[None]:
    """Turns any error but ours, ``MemoryError`` and interrupts into a ``FormatError`` about
    ``where`` (polars' errors, its ``PanicException`` — a ``BaseException`` — and NumPy's)."""
    try:
        yield
    except (FormatError, MemoryError, KeyboardInterrupt, SystemExit, GeneratorExit):
        raise
    except BaseException as e:
        raise FormatError(f"{where}: unreadable: {type(e).__name__}: {e}") from None


def sha256(path: Path) -> str:
    """Hex SHA-256 of a file, read in 1 MiB pieces."""
    h = hashlib.sha256()
    with path.open("rb") as f:
        while block := f.read(1 << 20):
            h.update(block)
    return h.hexdigest()


def file_entry(path: Path) -> dict[str, Any]:
    """The manifest's record of a file: size and checksum."""
    return {"bytes": path.stat().st_size, "sha256": sha256(path)}


def check_file(path: Path, entry: Any, *, hash_it: bool) -> None:
    """``path`` exists with the size (and, with ``hash_it``, the checksum) of ``entry``."""
    if not isinstance(entry, dict) or not isinstance(entry.get("bytes"), int):
        raise FormatError(f"{path.parent / 'manifest.json'}: bad entry for {path.name}")
    if not path.is_file():
        raise FormatError(f"{path}: missing")
    size = path.stat().st_size
    if size != entry["bytes"]:
        raise FormatError(f"{path}: {size} bytes, the manifest says {entry['bytes']} "
                          "(truncated or changed)")  # fmt: skip
    if hash_it and sha256(path) != entry.get("sha256"):
        raise FormatError(f"{path}: checksum mismatch with the manifest (corrupt)")


_TYPES: dict[str, tuple[type, ...]] = {
    "format": (str,), "version": (int,), "source": (str,), "sensor": (str,),
    "sensor_mount": (list,), "scenario": (str,), "route_id": (str,), "params": (dict,),
    "frames": (int,), "points": (int,),
}  # fmt: skip


def check_manifest(meta: Any, where: Path) -> None:
    """The manifest's schema: required keys of the right types, finite mount, counts >= 0."""
    if not isinstance(meta, dict):
        raise FormatError(f"{where}: not a JSON object")
    for key, types in _TYPES.items():
        if key not in meta:
            raise FormatError(f"{where}: lacks {key!r}")
        v = meta[key]
        if not isinstance(v, types) or isinstance(v, bool):
            raise FormatError(f"{where}: {key!r} is {type(v).__name__}, not {types[0].__name__}")
    if meta["frames"] < 0 or meta["points"] < 0:
        raise FormatError(f"{where}: negative counts")
    seed = meta.get("seed")
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool)):
        raise FormatError(f"{where}: 'seed' is not a whole number")
    mount = meta["sensor_mount"]
    if len(mount) != 6 or not all(isinstance(v, (int, float)) and math.isfinite(v)
                                  for v in mount):  # fmt: skip
        raise FormatError(f"{where}: 'sensor_mount' is not 6 finite numbers")


def npy_rows(path: Path, dtype: str, row: tuple[int, ...]) -> int:
    """Checks a ``.npy`` header (dtype, C order, shape ``(P, *row)``, file long enough) and
    returns ``P``."""
    with reading(path):
        with path.open("rb") as f:
            version = np.lib.format.read_magic(f)
            if version == (1, 0):
                shape, fortran, dt = np.lib.format.read_array_header_1_0(f)
            elif version == (2, 0):
                shape, fortran, dt = np.lib.format.read_array_header_2_0(f)
            else:
                raise FormatError(f"{path}: unsupported .npy version {version}")
            start = f.tell()
    if fortran:
        raise FormatError(f"{path}: fortran_order is True; recordings are C order")
    if dt != np.dtype(dtype):
        raise FormatError(f"{path}: dtype {dt}, not {np.dtype(dtype)}")
    if len(shape) != 1 + len(row) or tuple(shape[1:]) != row:
        raise FormatError(f"{path}: shape {shape}, not (P, {', '.join(map(str, row))})")
    need = start + shape[0] * int(np.prod(row, dtype=np.int64)) * dt.itemsize
    if path.stat().st_size < need:
        raise FormatError(f"{path}: truncated ({path.stat().st_size} of {need} bytes)")
    return int(shape[0])


def check_columns(df: Any, where: Path, columns: Mapping[str, str]) -> None:
    """``df`` has every column of ``columns`` (name: ``"float"``, ``"int"``, ``"bool"``)."""
    import polars as pl

    kinds = {"float": pl.Float64, "int": pl.Int64, "bool": pl.Boolean}
    for name, kind in columns.items():
        if name not in df.columns:
            raise FormatError(f"{where}: lacks column {name!r}")
        if df[name].dtype != kinds[kind]:
            raise FormatError(f"{where}: column {name!r} is {df[name].dtype}, not {kind}")


def check_finite(values: np.ndarray, where: Path, what: str, *, nulls: bool = False) -> None:
    """All of ``values`` finite (NaN as null allowed with ``nulls`` for optional columns)."""
    v = np.asarray(values, dtype=np.float64)
    bad = ~np.isfinite(v)
    if nulls:
        bad &= ~np.isnan(v)
    if bad.any():
        raise FormatError(f"{where}: {what} not finite at row {int(np.argmax(bad))}")


def check_increasing(t: np.ndarray, where: Path, what: str, *, strict: bool) -> None:
    """Times that increase (strictly for frames, not decreasing for a state log)."""
    d = np.diff(np.asarray(t, dtype=np.float64))
    bad = d <= 0 if strict else d < 0
    if bad.any():
        raise FormatError(f"{where}: {what} do not increase at row {int(np.argmax(bad)) + 1}")

"""PCD files (the Point Cloud Library's format), read and written with NumPy.

Format as documented by PCL ("The PCD (Point Cloud Data) file format", pointclouds.org): an
ASCII header of ``VERSION``, ``FIELDS``, ``SIZE``, ``TYPE`` (``I`` signed, ``U`` unsigned,
``F`` float), ``COUNT``, ``WIDTH``, ``HEIGHT``, ``VIEWPOINT``, ``POINTS`` and ``DATA`` lines,
then the points, either as whitespace-separated text (``ascii``) or as packed little-endian
records (``binary``). ``binary_compressed`` (LZF) is refused with a clear error.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from octopath.atomic import write_atomic
from octopath.errors import FormatError

_MAX_HEADER = 1 << 16
_KINDS = {"I": "i", "U": "u", "F": "f"}
_VALID = {("I", 1), ("I", 2), ("I", 4), ("I", 8), ("U", 1), ("U", 2), ("U", 4), ("U", 8),
          ("F", 4), ("F", 8)}  # fmt: skip


@dataclass
class PcdCloud:
    """The fields of a PCD file by name, each an array of ``points`` rows (``(N,)`` or
    ``(N, count)``), plus the header's organisation and viewpoint."""

    fields: dict[str, np.ndarray]
    width: int
    height: int
    viewpoint: tuple[float, ...] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0)
    version: str = "0.7"
    data: str = "binary"

    @property
    def points(self) -> int:
        """Number of points."""
        return self.width * self.height

    def xyz(self) -> np.ndarray:
        """The ``x``, ``y``, ``z`` fields as a C-contiguous ``(N, 3)`` float32 array."""
        missing = [f for f in ("x", "y", "z") if f not in self.fields]
        if missing:
            raise KeyError(f"the cloud has no field(s) {missing}; it has {list(self.fields)}")
        return np.ascontiguousarray(
            np.column_stack([self.fields[f] for f in ("x", "y", "z")]), dtype=np.float32
        )


@dataclass
class _Header:
    names: list[str]
    sizes: list[int]
    types: list[str]
    counts: list[int]
    width: int
    height: int
    points: int
    viewpoint: tuple[float, ...]
    version: str
    data: str
    extra: dict[str, list[str]] = field(default_factory=dict)

    def dtype(self) -> np.dtype:
        parts = []
        for name, size, kind, count in zip(self.names, self.sizes, self.types, self.counts):
            base = np.dtype(f"<{_KINDS[kind]}{size}")
            parts.append((name, base) if count == 1 else (name, base, (count,)))
        return np.dtype(parts)


def _parse_header(raw: bytes, path: Path) -> tuple[_Header, int]:
    """Parses the header; returns it and the offset of the first data byte."""
    entries: dict[str, list[str]] = {}
    offset = 0
    while True:
        end = raw.find(b"\n", offset)
        if end < 0 or end > _MAX_HEADER:
            raise FormatError(f"{path}: no DATA line in the first {_MAX_HEADER} bytes; not a PCD")
        line = raw[offset:end].decode("ascii", errors="replace").strip()
        offset = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        entries[key.upper()] = values
        if key.upper() == "DATA":
            break

    def need(key: str) -> list[str]:
        if key not in entries:
            raise FormatError(f"{path}: header has no {key} line")
        return entries[key]

    def ints(key: str) -> list[int]:
        try:
            return [int(v) for v in need(key)]
        except ValueError:
            raise FormatError(f"{path}: {key} must be integers, got {need(key)}") from None

    names = need("FIELDS")
    sizes = ints("SIZE")
    types = [t.upper() for t in need("TYPE")]
    counts = ints("COUNT") if "COUNT" in entries else [1] * len(names)
    if not (len(names) == len(sizes) == len(types) == len(counts)) or not names:
        raise FormatError(
            f"{path}: FIELDS, SIZE, TYPE and COUNT disagree "
            f"({len(names)}, {len(sizes)}, {len(types)}, {len(counts)} entries)"
        )
    for name, t, s, c in zip(names, types, sizes, counts):
        if (t, s) not in _VALID or c < 1:
            raise FormatError(f"{path}: field {name!r} has unsupported TYPE {t} SIZE {s} COUNT {c}")
    # PCL pads records with fields named "_"; keep names unique.
    seen: dict[str, int] = {}
    unique = []
    for n in names:
        seen[n] = seen.get(n, 0) + 1
        unique.append(n if seen[n] == 1 else f"{n}_{seen[n] - 1}")

    def one(key: str, default: int | None = None) -> int:
        if key not in entries and default is not None:
            return default
        values = ints(key)
        if len(values) != 1:
            raise FormatError(f"{path}: {key} must be one integer, got {need(key)}")
        return values[0]

    width = one("WIDTH")
    height = one("HEIGHT", 1)
    points = one("POINTS", max(width, 0) * max(height, 0))
    if width < 0 or height < 0 or points != width * height:
        raise FormatError(f"{path}: POINTS {points} != WIDTH {width} x HEIGHT {height}")
    try:
        viewpoint = tuple(float(v) for v in entries.get("VIEWPOINT", "0 0 0 1 0 0 0".split()))
    except ValueError:
        viewpoint = ()
    if len(viewpoint) != 7:
        raise FormatError(f"{path}: VIEWPOINT must be 7 numbers, got {entries['VIEWPOINT']}")
    data = need("DATA")[0].lower() if need("DATA") else ""
    version = (entries.get("VERSION") or ["0.7"])[0]
    header = _Header(unique, sizes, types, counts, width, height, points, viewpoint, version, data)
    return header, offset


def read_pcd(path: str | os.PathLike[str]) -> PcdCloud:
    """Reads an ASCII or binary PCD file; raises :class:`FormatError` if it is malformed."""
    path = Path(path)
    raw = path.read_bytes()
    header, offset = _parse_header(raw, path)
    try:
        dtype = header.dtype()
    except ValueError as e:  # COUNT or the record size beyond what NumPy can describe
        raise FormatError(f"{path}: field sizes out of range ({e})") from None
    n = header.points
    if header.data == "binary":
        need = n * dtype.itemsize
        if len(raw) - offset < need:
            raise FormatError(
                f"{path}: truncated: {n} points need {need} data bytes, found {len(raw) - offset}"
            )
        records = np.frombuffer(raw, dtype=dtype, count=n, offset=offset)
    elif header.data == "ascii":
        text = raw[offset:].split()
        per_point = sum(header.counts)
        if len(text) < n * per_point:
            raise FormatError(
                f"{path}: truncated: {n} points x {per_point} values, found {len(text)} values"
            )
        records = np.empty(n, dtype=dtype)
        col, end = 0, n * per_point
        for name, kind, size, count in zip(header.names, header.types, header.sizes,
                                           header.counts):  # fmt: skip
            parts = [_ascii_values(text[c:end:per_point], kind, size, name, path)
                     for c in range(col, col + count)]  # fmt: skip
            records[name] = parts[0] if count == 1 else np.stack(parts, axis=1)
            col += count
    elif header.data == "binary_compressed":
        raise FormatError(f"{path}: DATA binary_compressed (LZF) is not supported; save as binary")
    else:
        raise FormatError(f"{path}: unknown DATA kind {header.data!r}")
    fields = {name: np.ascontiguousarray(records[name]) for name in header.names if name != "_"}
    h = header
    return PcdCloud(fields, h.width, h.height, h.viewpoint, h.version, h.data)


def _ascii_values(tokens: list[bytes], kind: str, size: int, name: str, path: Path
                  ) -> np.ndarray:  # fmt: skip
    """One column of a field's ASCII values, parsed as its TYPE and SIZE (whole numbers as
    integers, so 64-bit values keep every digit) and range-checked: ``300`` in a ``U 1`` field
    or ``1e39`` in an ``F 4`` field is an error, not a wrapped or infinite value."""
    dtype = np.dtype(f"<{_KINDS[kind]}{size}")
    where = f"{path}: field {name!r} (TYPE {kind} SIZE {size})"
    if kind == "F":
        try:
            wide = np.array(tokens, dtype=np.float64)
        except ValueError as e:
            raise FormatError(f"{where}: bad ASCII value: {e}") from None
        with np.errstate(over="ignore"):
            values = wide.astype(dtype)
        overflow = np.isfinite(wide) & ~np.isfinite(values)
        if overflow.any():
            row = int(np.argmax(overflow))
            raise FormatError(f"{where}: point {row}: {wide[row]} is out of range")
        return values
    try:
        return np.array(tokens, dtype=dtype)
    except (ValueError, OverflowError) as e:
        raise FormatError(f"{where}: bad or out-of-range ASCII value: {e}") from None


def write_pcd(
    path: str | os.PathLike[str],
    fields: Mapping[str, np.ndarray],
    *,
    binary: bool = True,
    width: int | None = None,
    height: int = 1,
    viewpoint: Sequence[float] = (0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
) -> None:
    """Writes fields (each ``(N,)`` or ``(N, count)``) as a PCD v0.7 file, atomically.

    ASCII output prints every value exactly (enough digits to read back the same float).
    """
    path = Path(path)
    if not fields:
        raise ValueError("write_pcd needs at least one field")
    arrays = {name: np.asarray(a) for name, a in fields.items()}
    n = len(next(iter(arrays.values())))
    names, sizes, types, counts, parts = [], [], [], [], []
    for name, a in arrays.items():
        if len(a) != n or a.ndim not in (1, 2):
            raise ValueError(f"field {name!r} must have {n} rows and 1 or 2 dimensions")
        kind = {"i": "I", "u": "U", "f": "F"}.get(a.dtype.kind)
        if kind is None or (kind, a.dtype.itemsize) not in _VALID:
            raise ValueError(f"field {name!r} has unsupported dtype {a.dtype}")
        count = 1 if a.ndim == 1 else a.shape[1]
        names.append(name)
        sizes.append(a.dtype.itemsize)
        types.append(kind)
        counts.append(count)
        base = a.dtype.newbyteorder("<")
        parts.append((name, base) if count == 1 else (name, base, (count,)))
    width = n // height if width is None else width
    if width * height != n:
        raise ValueError(f"width {width} x height {height} != {n} points")
    header = (
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\n"
        f"FIELDS {' '.join(names)}\nSIZE {' '.join(map(str, sizes))}\n"
        f"TYPE {' '.join(types)}\nCOUNT {' '.join(map(str, counts))}\n"
        f"WIDTH {width}\nHEIGHT {height}\nVIEWPOINT {' '.join(repr(float(v)) for v in viewpoint)}\n"
        f"POINTS {n}\nDATA {'binary' if binary else 'ascii'}\n"
    )
    records = np.empty(n, dtype=np.dtype(parts))
    for name, a in arrays.items():
        records[name] = a
    if binary:
        body = records.tobytes()
    else:
        lines = []
        for row in records:
            values = []
            for name in names:
                v = np.atleast_1d(row[name])
                values += [repr(float(x)) if v.dtype.kind == "f" else str(int(x)) for x in v]
            lines.append(" ".join(values))
        body = ("\n".join(lines) + ("\n" if lines else "")).encode("ascii")
    write_atomic(path, header.encode("ascii") + body)

"""How one LiDAR frame is stored in a recording's ``scans.bin`` (format version 2).

Each frame is one *chunk*, 8-byte aligned in ``scans.bin``, described by its row in
``frames.parquet`` (``layout, columns, has_intensity, has_ring, codec, chunk_offset,
chunk_bytes, raw_bytes, crc32``). Before compression a chunk holds, little-endian:

* ``layout == IMAGE`` (a range image, :class:`octopath.RangeCodec`): the ``(40, C)`` uint16
  ranges in 4 mm units as two byte planes (all low bytes, then all high bytes: they compress
  far better apart), then for firing columns the ``(C,)`` uint16 azimuths, then with
  ``has_intensity`` the ``(40, C)`` uint8 intensities;
* ``layout == POINTS`` (any other scan, e.g. a PointCloud2): ``(N, 3)`` float32 points, then
  with ``has_intensity`` ``(N,)`` float32, then with ``has_ring`` ``(N,)`` uint16.

``codec`` is ``RAW`` or ``ZSTD`` (level 1, chosen by measurement: ``benches/bench_recording.py``);
a chunk that does not shrink is kept raw, so its points are read as views of the mapped file.
``crc32`` is of the stored bytes, checked before anything is decoded.

Range-image chunks are made and read in Rust (:meth:`octopath.RangeCodec.encode_chunk`,
:meth:`~octopath.RangeCodec.decode_chunk`: checked, decompressed and turned into points in one
call, without NumPy temporaries); :func:`image_chunk` is the same layout in NumPy (the tests
compare the two), the rest serves point chunks.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from octopath.errors import FormatError

POINTS, IMAGE = 0, 1
RAW, ZSTD = 0, 1
ZSTD_LEVEL = 1
RINGS = 40
ALIGN = 8


def _zstd() -> Any:
    try:
        import zstandard
    except ImportError as e:  # pragma: no cover - only without the extra
        raise ImportError("recordings need zstandard: pip install 'octopath[data]'") from e
    return zstandard


@dataclass
class Chunk:
    """A frame's stored bytes and the frame-table fields that describe them."""

    data: bytes
    layout: int
    columns: int
    has_intensity: bool
    has_ring: bool
    codec: int
    raw_bytes: int
    crc32: int
    """CRC-32 of the stored bytes."""


def _planes(rng: np.ndarray) -> bytes:
    rng = np.asarray(rng, np.uint16)
    return (rng & 0xFF).astype(np.uint8).tobytes() + (rng >> 8).astype(np.uint8).tobytes()


def _compress(raw: bytes, compress: bool) -> tuple[bytes, int]:
    if compress and raw:
        packed = _zstd().ZstdCompressor(level=ZSTD_LEVEL).compress(raw)
        if len(packed) < len(raw):
            return packed, ZSTD
    return raw, RAW


def image_chunk(rng: np.ndarray, azimuth: np.ndarray, intensity: np.ndarray | None,
                compress: bool) -> Chunk:  # fmt: skip
    """The chunk of a range image (``intensity`` ``(40, C)`` uint8 or None)."""
    parts = [_planes(rng), np.asarray(azimuth, "<u2").tobytes()]
    if intensity is not None:
        parts.append(np.asarray(intensity, np.uint8).tobytes())
    raw = b"".join(parts)
    data, codec = _compress(raw, compress)
    return Chunk(data, IMAGE, rng.shape[1], intensity is not None, True, codec, len(raw),
                 zlib.crc32(data))  # fmt: skip


def encoded_image_chunk(codec: Any, points: np.ndarray, ring: np.ndarray,
                        column: np.ndarray | None, intensity: np.ndarray | None,
                        compress: bool,
                        units: np.ndarray | None = None) -> Chunk | None:  # fmt: skip
    """The chunk of a scan that is exactly a range image of ``codec`` (a
    :class:`octopath.RangeCodec`), made in Rust; ``None`` when it is not one. ``units`` (the
    ranges in 4 mm units, with ``column``) are checked cells, not derived ones."""
    out = codec.encode_chunk(points, ring, column, intensity, compress, units)
    if out is None:
        return None
    data, columns, kind, raw_bytes, crc = out
    return Chunk(data, IMAGE, columns, intensity is not None, True, kind, raw_bytes, crc)


def points_chunk(points: np.ndarray, intensity: np.ndarray | None, ring: np.ndarray | None,
                 compress: bool) -> Chunk:  # fmt: skip
    """The chunk of a plain point cloud."""
    parts = [np.asarray(points, "<f4").tobytes()]
    if intensity is not None:
        parts.append(np.asarray(intensity, "<f4").tobytes())
    if ring is not None:
        parts.append(np.asarray(ring, "<u2").tobytes())
    raw = b"".join(parts)
    data, codec = _compress(raw, compress)
    return Chunk(data, POINTS, 0, intensity is not None, ring is not None, codec, len(raw),
                 zlib.crc32(data))  # fmt: skip


def expected_raw_bytes(layout: Any, count: Any, columns: Any, firing: bool,
                       has_intensity: Any, has_ring: Any) -> np.ndarray:  # fmt: skip
    """The size a chunk must have once decompressed: of one frame, or frame by frame of
    arrays (int64: the caller keeps the sizes small enough not to overflow)."""
    has_intensity = np.asarray(has_intensity, np.int64)
    has_ring = np.asarray(has_ring, np.int64)
    image = RINGS * np.asarray(columns, np.int64) * (2 + has_intensity) + 2 * columns * firing
    points = np.asarray(count, np.int64) * (12 + 4 * has_intensity + 2 * has_ring)
    return np.where(np.asarray(layout) == IMAGE, image, points)


def unpack(stored: memoryview, row: dict[str, Any], where: str) -> memoryview | bytes:
    """The raw bytes of a chunk, checked (crc32, size); ``where`` names file and frame."""
    if zlib.crc32(stored) != row["crc32"]:
        raise FormatError(f"{where}: checksum mismatch (corrupt or truncated)")
    if row["codec"] == RAW:
        raw: memoryview | bytes = stored
    elif row["codec"] == ZSTD:
        zstd = _zstd()
        try:
            raw = zstd.ZstdDecompressor().decompress(stored, max_output_size=row["raw_bytes"])
        except zstd.ZstdError as e:
            raise FormatError(f"{where}: undecodable chunk: {e}") from None
    else:
        raise FormatError(f"{where}: unknown codec {row['codec']}")
    if len(raw) != row["raw_bytes"]:
        raise FormatError(f"{where}: chunk holds {len(raw)} bytes, not {row['raw_bytes']}")
    return raw


_Arrays = tuple[np.ndarray, np.ndarray | None, np.ndarray | None]


def points_arrays(raw: memoryview | bytes, count: int, has_intensity: bool,
                  has_ring: bool) -> _Arrays:  # fmt: skip
    """``(points (N, 3), intensity or None, ring or None)``, views of ``raw``."""
    pts = np.frombuffer(raw, "<f4", 3 * count).reshape(count, 3)
    at = 12 * count
    inten = ring = None
    if has_intensity:
        inten = np.frombuffer(raw, "<f4", count, at)
        at += 4 * count
    if has_ring:
        ring = np.frombuffer(raw, "<u2", count, at)
    return pts, inten, ring

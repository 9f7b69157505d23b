"""Recordings are checked before they are trusted (issue #15, item 3): each corruption found by
hand, and seeded mutations of every file, give a ``FormatError`` naming the file, never a
crash, a foreign exception or silently wrong scans."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from octopath.data import checks
from octopath.data.recording import Recording
from octopath.errors import FormatError
from octopath.testing.recordings_v1 import write_v1

from .test_recording import _drive, _scans, _states


def _read_all(path: Path) -> None:
    rec = Recording(path)
    rec.verify()


@pytest.fixture(scope="module")
def v2(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("v2") / "rec"
    _drive(path, 12, seed=1)
    return path


@pytest.fixture(scope="module")
def v1(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("v1") / "rec"
    write_v1(path, _scans(12, seed=1), *_states(12))
    return path


def _copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


def _rewrite_frames(path: Path, change) -> None:
    """Rewrites frames.parquet through ``change`` and, for version 2, updates its checksum in
    the manifest, so that the structural checks (not the checksum) must catch it."""
    f = path / "frames.parquet"
    change(pl.read_parquet(f)).write_parquet(f)
    m = json.loads((path / "manifest.json").read_text())
    if m["version"] == 2:
        m["files"]["frames.parquet"] = checks.file_entry(f)
        (path / "manifest.json").write_text(json.dumps(m))


@pytest.mark.parametrize("version", [1, 2])
@pytest.mark.parametrize("case, change, match", [
    ("offsets_shifted_past_the_end", lambda d: d.with_columns(pl.col("offset") + 10**6),
     "offset"),
    ("counts_multiplied", lambda d: d.with_columns(pl.col("count") * 3), "count|offset"),
    ("counts_negative", lambda d: d.with_columns(-pl.col("count")), "count"),
    ("counts_zero", lambda d: d.with_columns(pl.lit(0, pl.Int64).alias("count")),
     "count|offset"),
    ("times_not_increasing", lambda d: d.with_columns(pl.col("t").reverse()), "increase"),
    ("nan_pose", lambda d: d.with_columns(pl.lit(float("nan")).alias("yaw")), "finite"),
    ("column_missing", lambda d: d.drop("x"), "lacks column"),
    ("frames_missing", lambda d: d.head(5), "frames"),
])  # fmt: skip
def test_corrupt_frame_tables(tmp_path, v1, v2, version, case, change, match):
    path = _copy(v1 if version == 1 else v2, tmp_path / case)
    _rewrite_frames(path, change)
    with pytest.raises(FormatError, match=match) as e:
        _read_all(path)
    assert "frames.parquet" in str(e.value)


def test_npy_fortran_order_is_refused(tmp_path, v1):
    path = _copy(v1, tmp_path / "f")
    pts = np.load(path / "points.npy")
    np.save(path / "points.npy", np.asfortranarray(pts))
    with pytest.raises(FormatError, match=r"points.npy.*fortran_order"):
        Recording(path)


@pytest.mark.parametrize("dtype", [np.float64, np.int32])
def test_npy_wrong_dtype_is_refused(tmp_path, v1, dtype):
    path = _copy(v1, tmp_path / "d")
    np.save(path / "ring.npy", np.load(path / "ring.npy").astype(dtype))
    with pytest.raises(FormatError, match=r"ring.npy.*dtype"):
        Recording(path)


@pytest.mark.parametrize("version", [1, 2])
def test_nan_in_route_is_refused(tmp_path, v1, v2, version):
    path = _copy(v1 if version == 1 else v2, tmp_path / "r")
    pl.DataFrame({"x": [0.0, float("nan")], "y": [0.0, 1.0]}).write_parquet(path / "route.parquet")
    if version == 2:  # with its checksum updated, the value check must still refuse it
        m = json.loads((path / "manifest.json").read_text())
        m["files"]["route.parquet"] = checks.file_entry(path / "route.parquet")
        (path / "manifest.json").write_text(json.dumps(m))
    with pytest.raises(FormatError, match=r"route.parquet.*not finite"):
        Recording(path).route()


def test_truncated_and_checksum_mismatched_files(tmp_path, v2):
    path = _copy(v2, tmp_path / "t")
    raw = (path / "states.parquet").read_bytes()
    (path / "states.parquet").write_bytes(raw[:-10])
    with pytest.raises(FormatError, match=r"states.parquet.*truncated"):
        Recording(path)
    (path / "states.parquet").write_bytes(raw[:-10] + b"0123456789")
    with pytest.raises(FormatError, match=r"states.parquet.*checksum"):
        Recording(path)
    path = _copy(v2, tmp_path / "s")
    data = bytearray((path / "scans.bin").read_bytes())
    frames = pl.read_parquet(path / "frames.parquet")
    at = int(frames["chunk_offset"][7]) + 3
    data[at] ^= 0xFF
    (path / "scans.bin").write_bytes(bytes(data))
    rec = Recording(path)  # scans.bin is checked per frame as frames are read
    rec.scan(6)
    with pytest.raises(FormatError, match=r"scans.bin, frame 7: checksum"):
        rec.scan(7)
    with pytest.raises(FormatError, match=r"scans.bin.*checksum"):
        rec.verify()


def _mutate(data: bytes, rng: np.random.Generator) -> bytes:
    b = bytearray(data)
    kind = rng.integers(4)
    if kind == 0 and b:  # flip bytes
        for i in rng.integers(0, len(b), int(rng.integers(1, 9))):
            b[i] ^= int(rng.integers(1, 256))
    elif kind == 1:  # truncate
        del b[int(rng.integers(0, len(b) + 1)) :]
    elif kind == 2 and b:  # overwrite a run with one value
        i = int(rng.integers(0, len(b)))
        b[i : i + 16] = bytes([int(rng.integers(256))]) * len(b[i : i + 16])
    else:  # insert junk
        i = int(rng.integers(0, len(b) + 1))
        b[i:i] = rng.bytes(int(rng.integers(1, 32)))
    return bytes(b)


@pytest.mark.parametrize("version", [1, 2])
def test_seeded_mutations_give_format_errors_only(tmp_path, v1, v2, version):
    """120 seeded mutations per version over every file: each either reads (a change that
    does not matter, or values nothing can check in version 1) or is a ``FormatError`` that
    names the file mutated or the folder; no other exception, no crash."""
    src = v1 if version == 1 else v2
    names = sorted(p.name for p in src.iterdir())
    rng = np.random.default_rng(1500 + version)
    outcomes = {"read": 0, "refused": 0}
    for k in range(120):
        name = names[k % len(names)]
        path = _copy(src, tmp_path / f"m{k}")
        (path / name).write_bytes(_mutate((path / name).read_bytes(), rng))
        try:
            _read_all(path)
            outcomes["read"] += 1
        except FormatError as e:
            assert str(path) in str(e), e
            outcomes["refused"] += 1
        shutil.rmtree(path)
    assert outcomes["refused"] > 60, outcomes
    if version == 2:
        # Every byte of a version-2 recording is covered by a checksum or a check, except
        # JSON whitespace and fields the reader does not use.
        assert outcomes["read"] < 20, outcomes

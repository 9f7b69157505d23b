"""PCD reading and writing: the real capture, round trips, and broken files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from octopath.data import read_pcd, write_pcd
from octopath.errors import FormatError


def test_reads_the_real_ground_truth(pandar_pcd: Path):
    cloud = read_pcd(pandar_pcd)
    assert cloud.points == 56_762 and cloud.data == "binary"
    xyz = cloud.xyz()
    assert xyz.shape == (56_762, 3) and xyz.dtype == np.float32 and xyz.flags.c_contiguous
    # Raw little-endian float32 triples follow the header: check against a plain byte read.
    raw = pandar_pcd.read_bytes()
    body = raw[raw.index(b"DATA binary\n") + len(b"DATA binary\n") :]
    np.testing.assert_array_equal(xyz, np.frombuffer(body, "<f4").reshape(-1, 3))
    r = np.linalg.norm(xyz, axis=1)
    assert 0.3 - 1e-5 <= r.min() and r.max() <= 200.0  # the decoder kept 0.3 m to 200 m


@pytest.mark.parametrize("binary", [True, False])
def test_round_trip_mixed_fields(tmp_path: Path, binary: bool):
    rng = np.random.default_rng(0)
    n = 257
    fields = {
        "x": rng.normal(size=n).astype(np.float32),
        "y": rng.normal(size=n).astype(np.float32),
        "z": rng.normal(size=n),
        "intensity": rng.integers(0, 255, n).astype(np.uint8),
        "ring": rng.integers(0, 40, n).astype(np.uint16),
        "t": rng.integers(-(2**40), 2**40, n),
        "normal": rng.normal(size=(n, 3)).astype(np.float32),
    }
    fields["x"][3] = np.nan
    path = tmp_path / "c.pcd"
    write_pcd(path, fields, binary=binary)
    back = read_pcd(path)
    assert back.data == ("binary" if binary else "ascii")
    assert list(back.fields) == list(fields)
    for name, a in fields.items():
        assert back.fields[name].dtype == a.dtype
        np.testing.assert_array_equal(back.fields[name], a)


@settings(max_examples=40, deadline=None)
@given(
    hnp.arrays(np.float32, st.tuples(st.integers(0, 50), st.just(3)), elements=st.floats(width=32)),
    st.booleans(),
)
def test_round_trip_any_xyz(tmp_path_factory, xyz, binary):
    path = tmp_path_factory.mktemp("pcd") / "c.pcd"
    write_pcd(path, {"x": xyz[:, 0], "y": xyz[:, 1], "z": xyz[:, 2]}, binary=binary)
    np.testing.assert_array_equal(read_pcd(path).xyz(), xyz)


def test_truncated_and_corrupt_files_give_format_errors(tmp_path: Path, pandar_pcd: Path):
    raw = pandar_pcd.read_bytes()
    cut = tmp_path / "cut.pcd"
    cut.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(FormatError, match="truncated"):
        read_pcd(cut)
    garbage = tmp_path / "garbage.pcd"
    garbage.write_bytes(np.random.default_rng(1).bytes(100_000).replace(b"\n", b" "))
    with pytest.raises(FormatError, match="DATA"):
        read_pcd(garbage)
    bad = tmp_path / "bad.pcd"
    bad.write_bytes(raw.replace(b"POINTS 56762", b"POINTS 99"))
    with pytest.raises(FormatError, match="POINTS"):
        read_pcd(bad)
    lzf = tmp_path / "lzf.pcd"
    lzf.write_bytes(raw.replace(b"DATA binary", b"DATA binary_compressed"))
    with pytest.raises(FormatError, match="binary_compressed"):
        read_pcd(lzf)
    words = tmp_path / "words.pcd"
    words.write_bytes(b"FIELDS x\nSIZE 4\nTYPE F\nCOUNT 1\nWIDTH 2\nHEIGHT 1\nDATA ascii\n1.0 x\n")
    with pytest.raises(FormatError, match="ASCII"):
        read_pcd(words)


def test_write_rejects_bad_fields(tmp_path: Path):
    with pytest.raises(ValueError, match="rows"):
        write_pcd(tmp_path / "a.pcd", {"x": np.zeros(3, np.float32), "y": np.zeros(2, np.float32)})
    with pytest.raises(ValueError, match="dtype"):
        write_pcd(tmp_path / "a.pcd", {"x": np.zeros(3, np.complex64)})
    assert not list(tmp_path.iterdir())

"""The recording format: write a drive, read it back, refuse broken folders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from octopath.data.recording import SHARD_SCANS, Recording, RecordingWriter, Scan
from octopath.errors import FormatError


def _drive(path: Path, n_scans: int = 2 * SHARD_SCANS + 17) -> list[Scan]:
    rng = np.random.default_rng(0)
    scans = []
    with_gt = RecordingWriter(path, source="test", params={"seed": 0})
    for k in range(n_scans):
        n = int(rng.integers(0, 300))
        scans.append(
            Scan(
                t=0.1 * k,
                pose=np.array([k * 0.05, 0.0, 0.01 * k]),
                points=rng.normal(size=(n, 3)).astype(np.float32),
                intensity=rng.uniform(0, 255, n).astype(np.float32),
                ring=rng.integers(0, 40, n).astype(np.uint16),
                true_pose=None if k % 2 else np.array([k * 0.05, 0.01, 0.01 * k]),
            )
        )
        with_gt.add_scan(scans[-1])
    t = np.arange(10 * n_scans) * 0.01
    states = {c: np.sin(t + i) for i, c in enumerate(("x", "y", "yaw", "v", "omega"))}
    with_gt.finish({"t": t, **states}, np.column_stack([t, t**2]))
    return scans


def test_round_trip(tmp_path: Path):
    written = _drive(tmp_path / "d")
    rec = Recording(tmp_path / "d")
    assert rec.num_scans == len(written) and len(rec.shards) == 3
    assert rec.meta["params"] == {"seed": 0}
    read = list(rec.scans())
    assert len(read) == len(written)
    for a, b in zip(written, read):
        assert a.t == b.t
        np.testing.assert_array_equal(a.pose, b.pose)
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.intensity, b.intensity)
        np.testing.assert_array_equal(a.ring, b.ring)
        if a.true_pose is None:
            assert b.true_pose is None
        else:
            np.testing.assert_array_equal(a.true_pose, b.true_pose)
    np.testing.assert_array_equal(rec.scan_times(), [s.t for s in written])
    assert rec.states()["t"].shape == (10 * len(written),)
    assert rec.route().shape == (10 * len(written), 2)
    meta = pl.read_parquet_metadata(tmp_path / "d" / "states.parquet")
    assert json.loads(meta["octopath"])["format"] == "octopath-recording"


def test_refuses_unfinished_and_corrupt_recordings(tmp_path: Path):
    w = RecordingWriter(tmp_path / "u", source="test")
    w.add_scan(Scan(0.0, np.zeros(3), np.zeros((5, 3), np.float32)))
    with pytest.raises(FormatError, match="not a finished recording"):
        Recording(tmp_path / "u")
    _drive(tmp_path / "d", 5)
    (tmp_path / "d" / "recording.json").write_text("{ nope")
    with pytest.raises(FormatError, match="JSON"):
        Recording(tmp_path / "d")
    _drive(tmp_path / "e", SHARD_SCANS + 1)
    (tmp_path / "e" / "scans-00001.parquet").unlink()
    with pytest.raises(FormatError, match="shards"):
        Recording(tmp_path / "e")
    with pytest.raises(FileExistsError):
        RecordingWriter(tmp_path / "e", source="again")


def test_rejects_bad_scans(tmp_path: Path):
    w = RecordingWriter(tmp_path / "b", source="test")
    with pytest.raises(ValueError, match="shape"):
        w.add_scan(Scan(0.0, np.zeros(3), np.zeros((5, 2), np.float32)))
    bad = np.zeros((5, 3), np.float32)
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        w.add_scan(Scan(0.0, np.zeros(3), bad))
    w.add_scan(Scan(1.0, np.zeros(3), np.zeros((5, 3), np.float32)))
    with pytest.raises(ValueError, match="increase"):
        w.add_scan(Scan(1.0, np.zeros(3), np.zeros((5, 3), np.float32)))
    with pytest.raises(ValueError, match="states lack"):
        w.finish({"t": np.zeros(3)}, np.zeros((2, 2)))

"""The recording format: write a drive, read it back, refuse broken folders."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from octopath.data.recording import Recording, RecordingWriter, Scan
from octopath.errors import FormatError


def _drive(path: Path, n_scans: int = 57, seed: int = 0) -> list[Scan]:
    rng = np.random.default_rng(seed)
    scans = []
    writer = RecordingWriter(path, source="test", seed=seed, scenario="unit", route_id="r1",
                             params={"seed": seed})  # fmt: skip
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
                wheel_speeds=None if k % 3 == 0 else (1.0 + k, 2.0 + k),
                gyro=0.01 * k,
            )
        )
        writer.add_scan(scans[-1])
    t = np.arange(10 * n_scans) * 0.01
    states = {c: np.sin(t + i) for i, c in enumerate(("x", "y", "yaw", "v", "omega"))}
    writer.finish({"t": t, **states}, np.column_stack([t, t**2]))
    return scans


def test_round_trip(tmp_path: Path):
    written = _drive(tmp_path / "d")
    rec = Recording(tmp_path / "d")
    assert rec.num_scans == len(written)
    assert rec.meta["params"] == {"seed": 0} and rec.meta["seed"] == 0
    read = list(rec.scans())
    assert len(read) == len(written)
    for a, b in zip(written, read):
        assert a.t == b.t and a.gyro == pytest.approx(b.gyro)
        np.testing.assert_array_equal(a.pose, b.pose)
        np.testing.assert_array_equal(a.points, b.points)
        np.testing.assert_array_equal(a.intensity, b.intensity)
        np.testing.assert_array_equal(a.ring, b.ring)
        assert a.wheel_speeds == b.wheel_speeds
        if a.true_pose is None:
            assert b.true_pose is None
        else:
            np.testing.assert_array_equal(a.true_pose, b.true_pose)
    # Points come back as views of the memory-mapped file, not copies.
    big = max(read, key=lambda s: len(s.points))
    assert not big.points.flags.owndata and isinstance(big.points.base, np.memmap)
    np.testing.assert_array_equal(rec.scan_times(), [s.t for s in written])
    frames = rec.frames()
    assert set(frames["scenario"]) == {"unit"} and set(frames["route_id"]) == {"r1"}
    assert frames["count"].sum() == rec.meta["points"]
    assert rec.states()["t"].shape == (10 * len(written),)
    assert rec.route().shape == (10 * len(written), 2)
    meta = pl.read_parquet_metadata(tmp_path / "d" / "states.parquet")
    assert json.loads(meta["octopath"])["format"] == "octopath-recording"
    assert np.load(tmp_path / "d" / "points.npy").shape == (rec.meta["points"], 3)


def test_same_input_same_bytes(tmp_path: Path):
    _drive(tmp_path / "a", 20, seed=3)
    _drive(tmp_path / "b", 20, seed=3)
    for name in ("frames.parquet", "points.npy", "intensity.npy", "ring.npy", "states.parquet",
                 "route.parquet", "manifest.json"):  # fmt: skip
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


def test_refuses_unfinished_and_corrupt_recordings(tmp_path: Path):
    w = RecordingWriter(tmp_path / "u", source="test")
    w.add_scan(Scan(0.0, np.zeros(3), np.zeros((5, 3), np.float32)))
    with pytest.raises(FormatError, match="not a finished recording"):
        Recording(tmp_path / "u")
    _drive(tmp_path / "d", 5)
    (tmp_path / "d" / "manifest.json").write_text("{ nope")
    with pytest.raises(FormatError, match="JSON"):
        Recording(tmp_path / "d")
    _drive(tmp_path / "e", 9)
    raw = (tmp_path / "e" / "points.npy").read_bytes()
    (tmp_path / "e" / "points.npy").write_bytes(raw[:-24])
    with pytest.raises(FormatError, match="point files"):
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

"""The recording format: write a drive, read it back exactly, refuse broken folders."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest

import octopath as op
from octopath.data.convert import convert, folder_bytes
from octopath.data.recording import LidarModel, Recording, RecordingWriter, Scan, layout_counts
from octopath.errors import FormatError
from octopath.sim import default_calibration, record_episode
from octopath.testing.recordings_v1 import write_v1

needs_calibration = pytest.mark.skipif(default_calibration() is None,
                                       reason="no Pandar40P calibration")  # fmt: skip


def _scans(n_scans: int = 57, seed: int = 0) -> list[Scan]:
    rng = np.random.default_rng(seed)
    scans = []
    for k in range(n_scans):
        n = int(rng.integers(0, 300))
        scans.append(Scan(
            t=0.1 * k, pose=np.array([k * 0.05, 0.0, 0.01 * k]),
            points=rng.normal(size=(n, 3)).astype(np.float32),
            intensity=rng.uniform(0, 255, n).astype(np.float32),
            ring=rng.integers(0, 40, n).astype(np.uint16),
            true_pose=None if k % 2 else np.array([k * 0.05, 0.01, 0.01 * k]),
            wheel_speeds=None if k % 3 == 0 else (1.0 + k, 2.0 + k), gyro=0.01 * k,
        ))  # fmt: skip
    return scans


def _states(n: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
    t = np.arange(10 * n) * 0.01
    states = {c: np.sin(t + i) for i, c in enumerate(("x", "y", "yaw", "v", "omega"))}
    return {"t": t, **states}, np.column_stack([t, t**2])


def _drive(path: Path, n_scans: int = 57, seed: int = 0, **kw) -> list[Scan]:
    scans = _scans(n_scans, seed)
    writer = RecordingWriter(path, source="test", seed=seed, scenario="unit", route_id="r1",
                             params={"seed": seed}, **kw)  # fmt: skip
    for s in scans:
        writer.add_scan(s)
    writer.finish(*_states(n_scans))
    return scans


def _same_scans(written, read) -> None:
    assert len(read) == len(written)
    for a, b in zip(written, read):
        assert a.t == b.t and a.gyro == pytest.approx(b.gyro)
        np.testing.assert_array_equal(a.pose, b.pose)
        assert b.points.dtype == np.float32 and b.points.shape == (len(a.points), 3)
        np.testing.assert_array_equal(
            b.points.view(np.uint32), np.asarray(a.points, np.float32).view(np.uint32)
        )
        n = len(a.points)  # absent intensity and ring read as zeros, as in version 1
        np.testing.assert_array_equal(np.zeros(n) if a.intensity is None else a.intensity,
                                      b.intensity)  # fmt: skip
        np.testing.assert_array_equal(np.zeros(n) if a.ring is None else a.ring, b.ring)
        assert a.wheel_speeds == b.wheel_speeds
        if a.true_pose is None:
            assert b.true_pose is None
        else:
            np.testing.assert_array_equal(a.true_pose, b.true_pose)


@pytest.mark.parametrize("compress", [True, False])
def test_round_trip(tmp_path: Path, compress: bool):
    written = _drive(tmp_path / "d", compress=compress)
    rec = Recording(tmp_path / "d")
    assert rec.num_scans == len(written) and rec.version == 2
    assert rec.meta["params"] == {"seed": 0} and rec.meta["seed"] == 0
    read = list(rec.scans())
    _same_scans(written, read)
    assert layout_counts(rec) == {"image": 0, "points": len(written)}  # no sensor model given
    if not compress:  # raw chunks are read as views of the mapped file, not copies
        big = max(read, key=lambda s: len(s.points))
        assert not big.points.flags.owndata
    np.testing.assert_array_equal(rec.scan_times(), [s.t for s in written])
    frames = rec.frames()
    assert set(frames["scenario"]) == {"unit"} and set(frames["route_id"]) == {"r1"}
    assert frames["count"].sum() == rec.meta["points"]
    assert rec.states()["t"].shape == (10 * len(written),)
    assert rec.route().shape == (10 * len(written), 2)
    meta = pl.read_parquet_metadata(tmp_path / "d" / "states.parquet")
    assert json.loads(meta["octopath"])["format"] == "octopath-recording"
    rec.verify()


def test_same_input_same_bytes(tmp_path: Path):
    _drive(tmp_path / "a", 20, seed=3)
    _drive(tmp_path / "b", 20, seed=3)
    names = sorted(p.name for p in (tmp_path / "a").iterdir())
    assert names == sorted(p.name for p in (tmp_path / "b").iterdir())
    for name in names:
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name


@needs_calibration
def test_simulated_scans_round_trip_as_range_images(tmp_path: Path):
    """Every simulated frame comes back bit-identical (points, rings) from its range image,
    and the recording is >= 10x smaller than the version-1 layout of the same scans."""
    sim = op.Simulator("streets", default_calibration(), duration=0.6, parallel=False)
    record_episode(sim, 5, tmp_path / "rec")
    ep = sim.episode(5)
    frames = [f for f in iter(ep.next_frame, None)]
    rec = Recording(tmp_path / "rec")
    assert rec.num_scans == len(frames) > 0
    assert layout_counts(rec) == {"image": len(frames), "points": 0}
    for f, s in zip(frames, rec.scans()):
        np.testing.assert_array_equal(s.points.view(np.uint32), f["points"].view(np.uint32))
        np.testing.assert_array_equal(s.ring, f["ring"])
        assert not s.intensity.any()  # simulated scans carry none, and none is stored
    v1 = [Scan(s.t, s.pose, s.points, ring=s.ring) for s in rec.scans()]
    write_v1(tmp_path / "v1", v1, rec.states(), rec.route())
    assert folder_bytes(tmp_path / "v1") >= 10 * folder_bytes(tmp_path / "rec")


@needs_calibration
def test_handed_over_units_are_checked_not_trusted(tmp_path: Path):
    """The simulator's per-point 4 mm units are the points' ranges; the writer stores the
    same chunk with them as without, and a frame whose units do not match its points is
    still stored exactly (as points)."""
    sim = op.Simulator("indoor", default_calibration(), duration=0.2, parallel=False)
    f = sim.episode(2).next_frame()
    pts, units = f["points"], f["units"]
    assert units is not None and units.dtype == np.uint16 and len(units) == len(pts) > 0
    np.testing.assert_allclose(np.linalg.norm(pts.astype(np.float64), axis=1) / 0.004, units,
                               rtol=0, atol=0.01)  # fmt: skip
    codec = LidarModel.from_calibration(default_calibration(), 0.2).codec
    ring = f["ring"].astype(np.uint16)
    derived = codec.encode_chunk(pts, ring, f["column"])
    assert derived is not None and codec.encode_chunk(pts, ring, f["column"], None, True,
                                                      units) == derived  # fmt: skip
    wrong = units.copy()
    wrong[len(wrong) // 2] += 1
    assert codec.encode_chunk(pts, ring, f["column"], None, True, wrong) is None
    w = RecordingWriter(tmp_path / "r", source="test", lidar=LidarModel.from_calibration(
        default_calibration(), 0.2))  # fmt: skip
    w.add_scan(Scan(f["t"], f["estimate"][:3], pts, ring=ring, column=f["column"], units=wrong))
    w.finish({k: np.zeros(2) for k in ("t", "x", "y", "yaw", "v", "omega")}, np.zeros((2, 2)))
    rec = Recording(tmp_path / "r")
    assert layout_counts(rec) == {"image": 0, "points": 1}
    np.testing.assert_array_equal(rec.scan(0).points.view(np.uint32), pts.view(np.uint32))
    with pytest.raises(ValueError, match="column"):
        codec.encode_chunk(pts, ring, None, None, True, units)


@needs_calibration
def test_rust_chunks_are_the_documented_layout(tmp_path: Path):
    """The Rust chunk writer and reader agree with the NumPy statement of the layout in
    ``frame_store`` (planes, zstd, CRC-32 as zlib computes it), with and without intensity,
    and the reader rebuilds the simulator's points to the bit."""
    import zlib

    from octopath.data import frame_store

    sim = op.Simulator("indoor", default_calibration(), duration=0.2, parallel=False)
    f = sim.episode(2).next_frame()
    codec = LidarModel.from_calibration(default_calibration(), 0.2).codec
    pts, ring = np.ascontiguousarray(f["points"]), f["ring"].astype(np.uint16)
    rng, az = codec.encode(pts, ring)
    inten = np.random.default_rng(0).integers(1, 256, len(pts)).astype(np.uint8)
    plane = np.zeros((rng.shape[1], 40), np.uint8)
    plane[rng.T != 0] = inten  # the returns in decoding order: column by column
    for intensity, img in ((None, None), (inten, plane.T)):
        for compress in (False, True):
            rust = frame_store.encoded_image_chunk(codec, pts, ring, f["column"], intensity,
                                                   compress)  # fmt: skip
            numpy = frame_store.image_chunk(rng, az, img, compress)
            assert rust is not None
            assert rust == numpy and rust.crc32 == zlib.crc32(rust.data)
            back, back_ring, back_i = codec.decode_chunk(
                np.frombuffer(rust.data, np.uint8), codec=rust.codec, raw_bytes=rust.raw_bytes,
                crc32=rust.crc32, columns=rust.columns, count=len(pts),
                has_intensity=rust.has_intensity)  # fmt: skip
            np.testing.assert_array_equal(back.view(np.uint32), pts.view(np.uint32))
            np.testing.assert_array_equal(back_ring, ring)
            if intensity is None:
                assert back_i is None
            else:
                np.testing.assert_array_equal(back_i, inten.astype(np.float32))
    stored = np.frombuffer(rust.data, np.uint8)
    kw = dict(codec=rust.codec, raw_bytes=rust.raw_bytes, crc32=rust.crc32,
              columns=rust.columns, has_intensity=True)  # fmt: skip
    with pytest.raises(ValueError, match=r"holds \d+ points, not"):
        codec.decode_chunk(stored, count=len(pts) - 1, **kw)
    with pytest.raises(ValueError, match="checksum"):
        codec.decode_chunk(stored[:-1], count=len(pts), **kw)
    with pytest.raises(ValueError, match="codec"):
        codec.decode_chunk(stored, count=len(pts), **{**kw, "codec": 7})
    # Sizes nothing could hold are refused before anything is allocated or decompressed.
    huge = 2**62
    with pytest.raises(ValueError, match="cannot hold"):
        codec.decode_chunk(stored, count=huge, **kw)
    with pytest.raises(ValueError, match="cannot hold"):
        codec.decode_chunk(stored, count=len(pts), **{**kw, "columns": huge})
    with pytest.raises(ValueError, match=r"has \d+ bytes, not"):
        codec.decode_chunk(stored, count=len(pts), **{**kw, "raw_bytes": huge})
    # Points off the grid are no image: the writer keeps them as points.
    moved = pts.copy()
    moved[0, 0] = np.nextafter(moved[0, 0], np.float32(np.inf))
    assert codec.encode_chunk(moved, ring, f["column"]) is None


def test_version_1_recordings_open_and_convert(tmp_path: Path):
    scans = _scans(23, seed=4)
    write_v1(tmp_path / "old", scans, *_states(23))
    old = Recording(tmp_path / "old")
    assert old.version == 1
    _same_scans(scans, list(old.scans()))
    # Version 1 points are views of the memory-mapped files, as before.
    assert isinstance(old.scan(3).points.base, np.memmap)
    report = convert(tmp_path / "old", tmp_path / "new")
    assert report["frames"] == 23 and report["points"] == 23
    new = Recording(tmp_path / "new")
    assert new.version == 2
    _same_scans(scans, list(new.scans()))
    np.testing.assert_array_equal(new.route(), old.route())
    assert new.states().keys() == old.states().keys()


@needs_calibration
def test_convert_stores_exact_range_images(tmp_path: Path):
    """A version-1 recording of simulated scans converts to range images (given the sensor),
    and a recording of scans that are no images of it keeps its points."""
    sim = op.Simulator("indoor", default_calibration(), duration=0.3, parallel=False)
    ep = sim.episode(2)
    scans = [Scan(f["t"], f["estimate"][:3], f["points"], ring=f["ring"].astype(np.uint16))
             for f in iter(ep.next_frame, None)]  # fmt: skip
    write_v1(tmp_path / "old", scans, *_states(len(scans)), source="octopath-sim",
             params=sim.params)  # fmt: skip
    report = convert(tmp_path / "old", tmp_path / "new")
    assert report["image"] == len(scans) and report["bytes_out"] * 10 <= report["bytes_in"]
    _same_scans(scans, list(Recording(tmp_path / "new").scans()))


def test_writer_is_atomic(tmp_path: Path):
    w = RecordingWriter(tmp_path / "u", source="test")
    w.add_scan(Scan(0.0, np.zeros(3), np.zeros((5, 3), np.float32)))
    assert not (tmp_path / "u").exists()  # nothing at the destination until finished
    with pytest.raises(FormatError, match="not a finished recording"):
        Recording(tmp_path / "u")
    w.abort()
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(FileExistsError):
        _drive(tmp_path / "d", 3)
        RecordingWriter(tmp_path / "d", source="again")


def test_a_killed_writer_leaves_no_recording(tmp_path: Path):
    code = (
        "import numpy as np, sys\n"
        "from octopath.data.recording import RecordingWriter, Scan\n"
        f"w = RecordingWriter({str(tmp_path / 'k')!r}, source='test')\n"
        "for i in range(10**6):\n"
        "    w.add_scan(Scan(float(i), np.zeros(3), np.ones((500, 3), np.float32)))\n"
        "    if i == 20: print('writing', flush=True)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE)
    assert proc.stdout is not None and proc.stdout.readline().strip() == b"writing"
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert not (tmp_path / "k").exists()
    for folder in tmp_path.iterdir():  # only the hidden temporary folder, which no reader takes
        assert folder.name.startswith(".k.") and not (folder / "manifest.json").exists()


def test_rejects_bad_scans(tmp_path: Path):
    w = RecordingWriter(tmp_path / "b", source="test")
    with pytest.raises(ValueError, match="shape"):
        w.add_scan(Scan(0.0, np.zeros(3), np.zeros((5, 2), np.float32)))
    bad = np.zeros((5, 3), np.float32)
    bad[2, 1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        w.add_scan(Scan(0.0, np.zeros(3), bad))
    with pytest.raises(ValueError, match="pose"):
        w.add_scan(Scan(0.0, np.array([0.0, np.nan, 0.0]), np.zeros((5, 3), np.float32)))
    w.add_scan(Scan(1.0, np.zeros(3), np.zeros((5, 3), np.float32)))
    with pytest.raises(ValueError, match="increase"):
        w.add_scan(Scan(1.0, np.zeros(3), np.zeros((5, 3), np.float32)))
    with pytest.raises(ValueError, match="states lack"):
        w.finish({"t": np.zeros(3)}, np.zeros((2, 2)))
    w.abort()


def test_lidar_model_round_trips_through_the_manifest(tmp_path: Path):
    model = LidarModel(tuple(np.linspace(-25, 15, 40)), tuple([1.0, -3.0] * 20), 0.4)
    assert LidarModel.from_json(json.loads(json.dumps(model.to_json())), tmp_path) == model
    with pytest.raises(FormatError, match="lidar"):
        LidarModel.from_json({"elevation_deg": [0.0] * 3, "azimuth_offset_deg": [0.0] * 3,
                              "azimuth_step": None}, tmp_path)  # fmt: skip


def test_convert_command(tmp_path: Path, capsys):
    from octopath.cli import main

    scans = _scans(5, seed=6)
    write_v1(tmp_path / "old", scans, *_states(5))
    assert main(["convert", str(tmp_path / "old"), str(tmp_path / "new")]) == 0
    assert "5 frames" in capsys.readouterr().out
    _same_scans(scans, list(Recording(tmp_path / "new").scans()))
    (tmp_path / "bad").mkdir()
    assert main(["convert", str(tmp_path / "bad"), str(tmp_path / "x")]) == 2
    assert "not a finished recording" in capsys.readouterr().err

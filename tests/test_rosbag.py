"""ROS 2 bags: the real Pandar capture, and bags written here with rosbags in both storages."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from octopath.data import rosbag
from octopath.errors import FormatError

from . import bags


def test_inspects_the_real_bag(pandar_dir: Path):
    info = rosbag.inspect_bag(pandar_dir / "bag")
    assert info.storage == "sqlite3"
    assert [(t.name, t.msgtype, t.count) for t in info.topics] == [
        ("/pandar_packets", rosbag.PANDAR_SCAN, 4)
    ]
    assert info.duration_s == pytest.approx(0.2995, abs=1e-3)  # metadata.yaml: 299518729 ns


def test_reads_pandar_scans_from_the_real_bag(pandar_dir: Path):
    scans = list(rosbag.iter_messages(pandar_dir / "bag", ["/pandar_packets"]))
    assert [t for _, t, _ in scans][-1] == 1673400149711850138
    counts = [len(rosbag.pandar_packets(m)) for _, _, m in scans]
    assert counts == [360, 359, 360, 360]
    packet = rosbag.pandar_packets(scans[3][2])[0]
    assert len(packet) == 1262 and packet[:2] == b"\xff\xee"  # 0xEEFF block flag, little-endian


def _write_bag(path: Path, storage: str) -> dict[str, np.ndarray]:
    """A bag with a PointCloud2, an Odometry and an Imu topic; returns what was written."""
    from rosbags.rosbag2 import StoragePlugin, Writer

    store = rosbag.typestore()
    rng = np.random.default_rng(0)
    xyz = rng.normal(size=(100, 3)).astype(np.float32)
    xyz[7] = np.nan
    intensity = rng.uniform(0, 255, 100).astype(np.float32)
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    yaws = np.linspace(-3, 3, 20)
    with Writer(path, version=9, storage_plugin=plugin) as w:
        c_pc = w.add_connection("/points", rosbag.POINTCLOUD2, typestore=store)
        c_od = w.add_connection("/odom", rosbag.ODOMETRY, typestore=store)
        c_imu = w.add_connection("/imu", rosbag.IMU, typestore=store)
        cloud = bags.pointcloud2(10**9, xyz, intensity)
        w.write(c_pc, 10**9, store.serialize_cdr(cloud, rosbag.POINTCLOUD2))
        for k, yaw in enumerate(yaws):
            t = 10**9 + k * 10**8
            odom = bags.odometry(t, float(k), 0.0, float(yaw), v=0.5)
            w.write(c_od, t, store.serialize_cdr(odom, rosbag.ODOMETRY))
            w.write(c_imu, t, store.serialize_cdr(bags.imu(t, 0.01 * k), rosbag.IMU))
    return {"xyz": xyz, "intensity": intensity, "yaw": yaws}


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_pointcloud2_odometry_imu_round_trip(tmp_path: Path, storage: str):
    written = _write_bag(tmp_path / "bag", storage)
    info = rosbag.inspect_bag(tmp_path / "bag")
    assert info.storage == storage
    assert info.topic_of_type(rosbag.POINTCLOUD2) == "/points"
    assert {t.name: t.count for t in info.topics} == {"/points": 1, "/odom": 20, "/imu": 20}

    (_, _, cloud), = rosbag.iter_messages(tmp_path / "bag", ["/points"])  # fmt: skip
    fields = rosbag.pointcloud2_fields(cloud)
    np.testing.assert_array_equal(fields["intensity"], written["intensity"])
    xyz = rosbag.pointcloud2_xyz(cloud)
    keep = np.isfinite(written["xyz"]).all(axis=1)
    np.testing.assert_array_equal(xyz, written["xyz"][keep])

    odom = rosbag.read_odometry(tmp_path / "bag", "/odom")
    np.testing.assert_allclose(odom["yaw"], written["yaw"], atol=1e-12)
    np.testing.assert_allclose(odom["t"], 1.0 + 0.1 * np.arange(20))
    np.testing.assert_array_equal(odom["x"], np.arange(20.0))
    imu = rosbag.read_imu(tmp_path / "bag", "/imu")
    np.testing.assert_allclose(imu["yaw_rate"], 0.01 * np.arange(20))


def test_missing_and_corrupt_bags(tmp_path: Path, pandar_dir: Path):
    with pytest.raises(FormatError):
        rosbag.inspect_bag(tmp_path)
    with pytest.raises(ValueError, match=r"/nope.*the bag has \['/"):
        list(rosbag.iter_messages(pandar_dir / "bag", ["/nope"]))
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "metadata.yaml").write_text("rosbag2_bagfile_information: [garbage")
    with pytest.raises(FormatError):
        rosbag.inspect_bag(broken)

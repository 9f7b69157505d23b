"""``octopath import`` and ``octopath inspect``: bags become recordings a user can read."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from octopath.data import rosbag
from octopath.data.importer import HESAI_MOUNT, import_bag, interpolate_pose, resample_path
from octopath.data.pandar import bag_revolutions
from octopath.data.recording import Recording, layout_counts

from . import bags


def motion(t: float) -> tuple[float, float, float]:
    """The test drive: a constant-speed arc, x(t), y(t), yaw(t) in closed form."""
    v, w = 0.8, 0.3
    return v / w * math.sin(w * t), v / w * (1 - math.cos(w * t)), w * t


def write_drive(path: Path, pandar_dir: Path, t0_ns: int, odom_span=(-0.5, 1.0)) -> None:
    """The real capture's packets plus a synthetic odometry (50 Hz) and IMU (100 Hz)."""
    from rosbags.rosbag2 import Writer

    store = rosbag.typestore()
    with Writer(path, version=9) as w:
        c_lidar = w.add_connection("/pandar_packets", rosbag.PANDAR_SCAN, typestore=store)
        c_odom = w.add_connection("/odom", rosbag.ODOMETRY, typestore=store)
        c_imu = w.add_connection("/imu/data", rosbag.IMU, typestore=store)
        for _, t, msg in rosbag.iter_messages(pandar_dir / "bag"):
            w.write(c_lidar, t, store.serialize_cdr(msg, rosbag.PANDAR_SCAN))
        for k in range(int((odom_span[1] - odom_span[0]) * 50) + 1):
            dt = odom_span[0] + k / 50
            t = t0_ns + round(dt * 1e9)
            x, y, yaw = motion(dt)
            w.write(c_odom, t, store.serialize_cdr(bags.odometry(t, x, y, yaw, 0.8, 0.3),
                                                   rosbag.ODOMETRY))  # fmt: skip
        for k in range(int((odom_span[1] - odom_span[0]) * 100) + 1):
            t = t0_ns + round((odom_span[0] + k / 100) * 1e9)
            w.write(c_imu, t, store.serialize_cdr(bags.imu(t, 0.3), rosbag.IMU))


@pytest.fixture(scope="module")
def drive(tmp_path_factory, pandar_dir: Path) -> tuple[Path, int]:
    t0 = rosbag.inspect_bag(pandar_dir / "bag").start_ns
    path = tmp_path_factory.mktemp("bag") / "drive"
    write_drive(path, pandar_dir, t0)
    return path, t0


def test_import_pandar_drive(tmp_path: Path, drive, pandar_dir: Path):
    bag, t0 = drive
    report = import_bag(bag, tmp_path / "rec", calibration=pandar_dir / "Pandar40P.csv",
                        progress=False)  # fmt: skip
    assert report.scans == 2 and report.odometry_samples == 76 and report.imu_samples == 151
    rec = Recording(tmp_path / "rec")
    np.testing.assert_allclose(rec.sensor_mount, HESAI_MOUNT)
    expected = list(bag_revolutions(pandar_dir / "bag", pandar_dir / "Pandar40P.csv"))
    scans = list(rec.scans())
    # Both revolutions are stored as range images, and the points rebuilt from them are the
    # decoder's to the bit, in the decoder's order, with its rings and intensities.
    assert layout_counts(rec) == {"image": 2, "points": 0}
    for scan, (stamp, rev) in zip(scans, expected):
        assert scan.t == pytest.approx(stamp * 1e-9, abs=1e-9)
        np.testing.assert_array_equal(scan.points.view(np.uint32), rev["xyz"].view(np.uint32))
        np.testing.assert_array_equal(scan.ring, rev["ring"])
        np.testing.assert_array_equal(scan.intensity, rev["intensity"].astype(np.float32))
        # The pose is the odometry interpolated at the scan time: on the arc within the
        # linear-interpolation error of 20 ms steps.
        np.testing.assert_allclose(scan.pose, motion(scan.t - t0 * 1e-9), atol=1e-3)
    states = rec.states()
    np.testing.assert_allclose(states["gyro"], 0.3)
    assert all(s.gyro == pytest.approx(0.3) for s in scans)
    assert rec.route().shape[1] == 2


def test_import_drops_scans_outside_the_odometry(tmp_path: Path, pandar_dir: Path):
    t0 = rosbag.inspect_bag(pandar_dir / "bag").start_ns
    write_drive(tmp_path / "bag", pandar_dir, t0, odom_span=(-0.5, 0.15))
    report = import_bag(tmp_path / "bag", tmp_path / "rec",
                        calibration=pandar_dir / "Pandar40P.csv", progress=False)  # fmt: skip
    assert report.scans == 1 and report.dropped_outside_odometry == 1


def test_import_pointcloud2_drive_and_errors(tmp_path: Path):
    from rosbags.rosbag2 import Writer

    store = rosbag.typestore()
    rng = np.random.default_rng(0)
    clouds = [rng.normal(size=(50, 3)).astype(np.float32) for _ in range(5)]
    with Writer(tmp_path / "bag", version=9) as w:
        c_pc = w.add_connection("/points", rosbag.POINTCLOUD2, typestore=store)
        c_od = w.add_connection("/odom", rosbag.ODOMETRY, typestore=store)
        for k in range(11):
            t = 10**9 + k * 10**8
            w.write(
                c_od, t, store.serialize_cdr(bags.odometry(t, 0.1 * k, 0.0, 0.0), rosbag.ODOMETRY)
            )
        for k, xyz in enumerate(clouds):
            t = 10**9 + 2 * k * 10**8 + 5 * 10**7
            msg = bags.pointcloud2(t, xyz, np.full(50, 7.0, np.float32))
            w.write(c_pc, t, store.serialize_cdr(msg, rosbag.POINTCLOUD2))
    report = import_bag(tmp_path / "bag", tmp_path / "rec", progress=False)
    assert report.scans == 5 and report.topics["imu"] == "None"
    scans = list(Recording(tmp_path / "rec").scans())
    for k, (scan, xyz) in enumerate(zip(scans, clouds)):
        np.testing.assert_array_equal(scan.points, xyz)
        np.testing.assert_allclose(scan.pose, [0.2 * k + 0.05, 0.0, 0.0], atol=1e-12)
        np.testing.assert_array_equal(scan.intensity, 7.0)
    # a topic that is not there: ValueError naming it and listing the bag's topics
    with pytest.raises(
        ValueError, match=r"odometry topic '/nope'; the bag has \['/odom', '/points'\]"
    ):
        import_bag(tmp_path / "bag", tmp_path / "rec2", odom_topic="/nope", progress=False)
    with pytest.raises(ValueError, match="not one of"):
        import_bag(tmp_path / "bag", tmp_path / "rec3", lidar_topic="/odom", progress=False)
    with pytest.raises(FileExistsError):
        import_bag(tmp_path / "bag", tmp_path / "rec", progress=False)


def test_pose_interpolation_and_resampling():
    t = np.array([0.0, 1.0])
    yaw = np.unwrap([3.0, -3.0])  # across the ±pi seam
    mid = interpolate_pose(0.5, t, np.array([0.0, 2.0]), np.array([0.0, 0.0]), yaw)
    assert mid[0] == 1.0 and abs(abs(mid[2]) - math.pi) < 0.15
    line = resample_path(np.array([[0.0, 0.0], [10.0, 0.0]]), 0.5)
    assert len(line) == 21 and np.allclose(np.diff(line[:, 0]), 0.5)


def run_cli(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "octopath.cli", *args], capture_output=True,
                          text=True, check=False)  # fmt: skip


def test_cli_import_and_inspect(tmp_path: Path, drive, pandar_dir: Path, pandar_pcd: Path):
    bag, _ = drive
    out = run_cli("import", str(bag), str(tmp_path / "rec"), "--calibration",
                  str(pandar_dir / "Pandar40P.csv"))  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "2 scans" in out.stdout
    rec = run_cli("inspect", str(tmp_path / "rec"))
    assert rec.returncode == 0 and "scans: 2" in rec.stdout
    b = run_cli("inspect", str(bag))
    assert (
        b.returncode == 0
        and "/pandar_packets" in b.stdout
        and "packets per message 359-360" in b.stdout
    )
    p = run_cli("inspect", str(pandar_pcd))
    assert p.returncode == 0 and "points: 56762" in p.stdout
    missing = run_cli("import", str(bag), str(tmp_path / "rec2"))
    assert missing.returncode == 2 and "calibration" in missing.stderr
    bad = run_cli("inspect", str(tmp_path / "nothing.txt"))
    assert bad.returncode == 2

"""MCAP logs: a tiny closed-loop drive and a recording, read back with the ``mcap`` reader."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import octopath as op
from octopath.closed_loop import drive
from octopath.data.inputs import DatasetConfig
from octopath.mcap_log import (
    MAP,
    PLAN,
    POSE,
    ROUTE,
    SCAN,
    TF,
    TF_STATIC,
    McapLog,
    cloud_fields,
    path_points,
    quaternion,
    read_log,
    top_view,
)  # fmt: skip


def messages(path: Path) -> dict[str, list[tuple[int, Any]]]:
    out: dict[str, list[tuple[int, Any]]] = {}
    for topic, t, msg in read_log(path):
        out.setdefault(topic, []).append((t, msg))
    return out


@pytest.fixture(scope="module")
def tiny_drive(tmp_path_factory, pandar_dir: Path) -> tuple[Path, Any, list[dict[str, Any]]]:
    """Three simulated seconds of an indoor drive, planned with follow-route, logged."""
    sim = op.Simulator("indoor", pandar_dir / "Pandar40P.csv", duration=3.0, azimuth_step=1.0,
                       actor_count=1)  # fmt: skip
    cfg = DatasetConfig(resolution=0.25, max_range=15.0)
    planner = op.LocalPlanner("follow-route", config=cfg)
    frames: list[dict[str, Any]] = []
    path = tmp_path_factory.mktemp("mcap") / "drive.mcap"
    with McapLog(path, mount=sim.mount) as log:
        result = drive(sim, 3, planner, on_frame=frames.append, log=log)
    return path, result, frames


def test_a_tiny_drive_reads_back_with_one_message_per_frame_and_plan(tiny_drive):
    path, result, frames = tiny_drive
    got = messages(path)
    assert len(frames) == 30 and len(result.plans) >= 5
    assert len(got[SCAN]) == len(got[POSE]) == len(got[TF]) == len(frames)
    assert len(got[PLAN]) == len(got[MAP]) == len(result.plans)
    assert len(got[ROUTE]) == len(got[TF_STATIC]) == 1
    np.testing.assert_allclose(path_points(got[ROUTE][0][1]), result.scene["route"], atol=1e-9)


def test_a_logged_point_cloud_decodes_to_the_frames_points(tiny_drive):
    path, _, frames = tiny_drive
    scans = messages(path)[SCAN]
    for i in (0, len(frames) // 2, len(frames) - 1):
        t, msg = scans[i]
        f = cloud_fields(msg)
        xyz = np.column_stack([f["x"], f["y"], f["z"]])
        np.testing.assert_array_equal(xyz, frames[i]["points"])
        assert t == round(frames[i]["t"] * 1e9) and msg.header.frame_id == "lidar"


def test_plans_and_poses_are_the_drives(tiny_drive):
    path, result, frames = tiny_drive
    got = messages(path)
    for (t, msg), plan in zip(got[PLAN], result.plans):
        assert t == round(plan.t * 1e9)
        np.testing.assert_allclose(path_points(msg)[1:], plan.world, atol=1e-12)
    for (_, msg), frame in zip(got[POSE], frames):
        p, q = msg.pose.position, msg.pose.orientation
        x, y, yaw = frame["estimate"][:3]
        assert (p.x, p.y) == pytest.approx((x, y), abs=1e-12)
        assert 2 * np.arctan2(q.z, q.w) == pytest.approx(np.angle(np.exp(1j * yaw)), abs=1e-9)


def test_quaternion_rotates_like_the_mount_matrix():
    from octopath.data.inputs import rotation

    rpy = (0.3, -0.2, 1.1)
    q = quaternion(*rpy)
    x, y, z, w = q["x"], q["y"], q["z"], q["w"]
    from_q = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # fmt: skip
    np.testing.assert_allclose(from_q, rotation(*rpy), atol=1e-12)


def test_a_recording_exports_with_its_scans(tmp_path):
    from octopath.cli import main
    from octopath.data.recording import Recording
    from octopath.testing.drives import write_drive

    rec_path = tmp_path / "rec"
    write_drive(rec_path, 0, duration=3.0)
    rec = Recording(rec_path)
    out = tmp_path / "rec.mcap"
    assert main(["export-mcap", str(rec_path), str(out), "--resolution", "0.4"]) == 0
    got = messages(out)
    assert len(got[SCAN]) == len(got[POSE]) == rec.num_scans
    assert 1 <= len(got[MAP]) <= rec.num_scans
    scan = rec.scan(5)
    f = cloud_fields(got[SCAN][5][1])
    np.testing.assert_array_equal(np.column_stack([f["x"], f["y"], f["z"]]), scan.points)


def test_an_aborted_log_leaves_no_file_and_a_bad_file_is_a_format_error(tmp_path):
    path = tmp_path / "x.mcap"
    with pytest.raises(RuntimeError):
        with McapLog(path) as log:
            log.pose(0.0, (0.0, 0.0, 0.0))
            raise RuntimeError("drive failed")
    assert not path.exists() and not list(tmp_path.iterdir())
    path.write_bytes(b"not an mcap file at all")
    with pytest.raises(op.FormatError, match=r"x\.mcap"):
        list(read_log(path))
    with pytest.raises(ValueError, match="mount"):
        McapLog(tmp_path / "y.mcap", mount=(0.0, 1.0))


def test_the_top_view_is_drawn_from_the_file(tiny_drive, tmp_path):
    import matplotlib.image

    path, _, _ = tiny_drive
    png = top_view(path, tmp_path / "top.png")
    img = matplotlib.image.imread(png)
    assert img.shape[0] > 100 and img.std() > 0.01

"""The simulator from Python: episodes, recordings, the dataset and octree downstream, the CLI."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import octopath as op
from octopath.sim import default_calibration, record_episode, simulate

CAL = default_calibration()
needs_cal = pytest.mark.skipif(CAL is None, reason="no Pandar40P calibration next to the repo")


def files_of(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


@needs_cal
def test_same_seed_gives_byte_identical_recordings(tmp_path: Path):
    sim = op.Simulator("streets", CAL, duration=1.5)
    a = record_episode(sim, 7, tmp_path / "a")
    b = record_episode(op.Simulator("streets", CAL, duration=1.5), 7, tmp_path / "b")
    assert a["frames"] == b["frames"] == 15 and a["points"] == b["points"] > 0
    fa, fb = files_of(tmp_path / "a"), files_of(tmp_path / "b")
    assert sorted(fa) == sorted(fb) and "manifest.json" in fa
    assert all(fa[k] == fb[k] for k in fa)
    other = record_episode(sim, 8, tmp_path / "c")
    assert files_of(tmp_path / "c")["scans.bin"] != fa["scans.bin"] or other["seed"] == 7


@needs_cal
def test_recording_reads_back_and_feeds_the_dataset(tmp_path: Path):
    from octopath.data.dataset import DatasetConfig, build_dataset
    from octopath.data.recording import Recording
    from octopath.grid import GridSpec

    sim = op.Simulator("indoor", CAL, duration=8.0, azimuth_step=1.0)
    summary = record_episode(sim, 3, tmp_path / "rec")
    rec = Recording(tmp_path / "rec")
    assert rec.num_scans == summary["frames"] == 80
    assert rec.meta["seed"] == 3 and rec.meta["scenario"] == "indoor"
    assert rec.meta["params"]["azimuth_step"] == 1.0 and rec.meta["params"]["duration"] == 8.0
    np.testing.assert_array_equal(rec.sensor_mount, [0, 0, 0.9, 0, 0, 0])
    scan = rec.scan(10)
    assert scan.points.dtype == np.float32 and scan.points.shape[1] == 3
    assert scan.true_pose is not None and abs(scan.t - 1.0) < 1e-9
    assert np.abs(scan.pose[:2] - scan.true_pose[:2]).max() < 0.5  # EKF close to the truth
    states = rec.states()
    assert len(states["t"]) == 801 and {"gt_x", "in_collision", "wheel_l"} <= set(states)
    assert rec.route().shape[1] == 2
    grid = GridSpec(cell=0.5, rows=16, cols=16, x_min=-2.0, y_min=-4.0)
    cfg = DatasetConfig(grid=grid, resolution=0.4, splits=(1, 0, 0))
    manifest = build_dataset([tmp_path / "rec"], tmp_path / "ds", cfg, workers=1, progress=False)
    assert sum(manifest["samples"].values()) > 0, manifest["samples"]


@needs_cal
def test_octree_from_simulated_scans_matches_the_scene():
    from octopath.data.dataset import sensor_to_world

    sim = op.Simulator("indoor", CAL, duration=3.0, obstacle_density=15.0, azimuth_step=0.4)
    ep = sim.episode(11)
    tree = op.Octree(0.2, threads=2)
    mount = np.asarray(sim.mount)
    while (f := ep.next_frame()) is not None:
        pts, origin = sensor_to_world(f["points"], f["pose_true"], mount)
        tree.insert_point_cloud(pts, origin, max_range=40.0)
    log, scene = ep.log(), ep.scene()
    assert ep.stats()["collisions"] == 0
    # The driven corridor, at 0.4 m above the ground, is free.
    path = np.column_stack([log["gt_x"], log["gt_y"], np.full(len(log["t"]), 0.4)])
    corridor = tree.classify(path.astype(np.float32))
    assert (corridor != 1).all() and (corridor == 0).mean() > 0.9
    # Obstacles within 30 m of the start: each has occupied cells on its surface, and none of
    # its interior is free.
    start = np.array([log["gt_x"][0], log["gt_y"][0]])
    hit = near = 0
    bx, cy = scene["obstacles"]["boxes"], scene["obstacles"]["cylinders"]
    shapes = [("box", c, h, yaw) for c, h, yaw in zip(bx["center"], bx["half_extents"], bx["yaw"])]
    shapes += [("cyl", c, r, 0.0) for c, r in zip(cy["center"], cy["radius"])]
    for kind, c, size, yaw in shapes:
        if np.linalg.norm(c - start) > 30.0:
            continue
        near += 1
        u = np.linspace(-1.2, 1.2, 13)
        gx, gy, gz = np.meshgrid(u, u, np.linspace(0.3, 1.2, 4), indexing="ij")
        if kind == "box":
            local = np.stack([gx.ravel() * size[0], gy.ravel() * size[1]], axis=1)
            inside = (np.abs(gx.ravel()) * size[0] < size[0] - 0.4) & (
                np.abs(gy.ravel()) * size[1] < size[1] - 0.4
            )
        else:
            local = np.stack([gx.ravel() * size, gy.ravel() * size], axis=1)
            inside = np.hypot(local[:, 0], local[:, 1]) < size - 0.4
        r = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        xyz = np.column_stack([local @ r.T + c, gz.ravel()]).astype(np.float32)
        labels = tree.classify(xyz)
        hit += bool((labels == 1).any())
        assert not (labels[inside] == 0).any()
    print(f"{hit} of {near} obstacles seen occupied")
    assert near >= 3 and hit >= 0.75 * near, (hit, near)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"family": "mars"},
        {"size": -1.0},
        {"size": 0.0},
        {"obstacle_density": 1000.0},
        {"obstacle_density": -1.0},
        {"actor_count": -2},
        {"actor_count": 10_000},
        {"actor_speed_scale": 0.0},
        {"duration": -5.0},
        {"duration": float("nan")},
        {"route_shape": "spiral"},
        {"route_shape": "highway"},  # not an indoor shape
        {"azimuth_step": 0.7},  # 360 / 0.7 is not whole
        {"dropout": 1.5},
        {"range_noise": -0.1},
        {"max_range": 0.1},  # below min_range
        {"mount_height": -1.0},
    ],
)
def test_bad_parameters_raise_before_anything_is_written(tmp_path: Path, kwargs):
    kwargs = {"family": "indoor", **kwargs}
    family = kwargs.pop("family")
    cal = CAL if CAL is not None else tmp_path / "missing.csv"
    with pytest.raises(ValueError):
        simulate(family, 1, 0, tmp_path / "out", calibration=cal, show_progress=False, **kwargs)
    assert not (tmp_path / "out").exists()
    if CAL is not None:
        with pytest.raises(ValueError):
            op.Simulator(family, CAL, **kwargs)


def test_bad_run_arguments(tmp_path: Path):
    sim = op.Simulator("indoor", None, duration=1.0)
    with pytest.raises(ValueError):
        sim.episode(-1)
    with pytest.raises(ValueError):
        sim.episode(0, mode="replay")
    with pytest.raises(ValueError, match="LiDAR"):
        record_episode(sim, 0, tmp_path / "x")
    assert not (tmp_path / "x").exists()
    for episodes, seed in ((0, 0), (1, -1)):
        with pytest.raises(ValueError):
            simulate("indoor", episodes, seed, tmp_path / "y", calibration=CAL)
    assert not (tmp_path / "y").exists()


@pytest.mark.parametrize("family", ["indoor", "streets", "outdoor"])
def test_expert_does_not_collide_on_short_seeded_episodes(family: str):
    sim = op.Simulator(family, None, duration=15.0)  # no LiDAR: the expert alone
    for seed in range(3):
        ep = sim.episode(seed)
        while ep.next_frame() is not None:
            pass
        stats = ep.stats()
        assert stats["collisions"] == 0 and stats["collision_fraction"] == 0.0, stats
        assert stats["collision_events"] == [] and stats["frames"] == 150
        assert stats["distance"] > 5.0 and stats["steps"] == 1501
        assert not ep.log()["in_collision"].any()


def test_drive_mode_follows_outside_commands():
    sim = op.Simulator("indoor", None, duration=2.0)
    ep = sim.episode(1, mode="drive")
    with pytest.raises(ValueError, match="record mode"):
        ep.next_frame()
    frames = [f for _ in range(100) if (f := ep.step_with(0.5, 0.0)) is not None]
    assert len(frames) == 10 and ep.time == pytest.approx(1.0)
    log = ep.log()
    assert np.allclose(log["cmd_v"][1:], 0.5) and 0.2 < log["gt_v"][-1] <= 0.6
    with pytest.raises(ValueError):
        ep.step_with(float("nan"), 0.0)
    record = sim.episode(1)
    with pytest.raises(ValueError, match="drive mode"):
        record.step_with(0.1, 0.0)


@needs_cal
def test_replay_scan_reproduces_a_recorded_frame():
    sim = op.Simulator("streets", CAL, duration=0.5, azimuth_step=1.0)
    ep = sim.episode(5)
    f = ep.next_frame()
    assert f is not None
    again = ep.scan_at(f["pose_true"], f["t"], f["index"])
    np.testing.assert_array_equal(again["points"], f["points"])
    np.testing.assert_array_equal(again["ring"], f["ring"])
    tracks = ep.actor_tracks([0.0, 0.5])
    assert tracks.shape == (len(ep.scene()["actors"]), 2, 3)


@needs_cal
def test_cli_simulate_writes_recordings_and_pictures(tmp_path: Path):
    out = subprocess.run(
        [sys.executable, "-m", "octopath.cli", "simulate", "--family", "outdoor", "--episodes",
         "2", "--seed", "4", "--duration", "1", "--azimuth-step", "0.4", "--pictures",
         str(tmp_path / "sim")],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "wrote 2 recordings" in out.stdout
    for k in range(2):
        assert (tmp_path / "sim" / f"outdoor-4-{k}" / "manifest.json").is_file()
        png = tmp_path / "sim" / f"outdoor-4-{k}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list((tmp_path / "sim").glob(".*tmp"))
    bad = subprocess.run(
        [sys.executable, "-m", "octopath.cli", "simulate", "--duration", "-1",
         str(tmp_path / "bad")],
        capture_output=True, text=True, check=False,
    )  # fmt: skip
    assert bad.returncode == 2 and "duration" in bad.stderr
    assert not (tmp_path / "bad").exists()


def test_replay_rederives_every_scan_and_the_top_view(tmp_path):
    from octopath.sim import replay

    cal = default_calibration()
    if cal is None:
        pytest.skip("no Pandar40P calibration beside the repository")
    sim = op.Simulator("indoor", cal, duration=1.5)
    record_episode(sim, 11, tmp_path / "rec")
    pairs = list(replay(tmp_path / "rec"))
    assert len(pairs) >= 10
    for recorded, derived in pairs:
        np.testing.assert_array_equal(recorded.points, derived["points"])
    out = subprocess.run([sys.executable, "-m", "octopath.cli", "replay", str(tmp_path / "rec"),
                          "--picture", str(tmp_path / "top.png")], capture_output=True, text=True,
                         check=False)  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "top.png").read_bytes()[:4] == b"\x89PNG"

"""octopath.LocalPlanner: the runtime loop equals the dataset builder's samples, bad input is
refused without changing the planner, the deadline falls back, and every method plans."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

import octopath as op
from octopath.data.dataset import (
    DatasetConfig,
    route_points,
    samples_from_recording,
    sensor_to_world,
)
from octopath.data.recording import Recording, RecordingWriter, Scan
from octopath.grid import GridSpec
from octopath.planners import METHODS, MethodResult
from octopath.testing.drives import write_drive

CFG = DatasetConfig(grid=GridSpec(cell=0.5, rows=24, cols=24, x_min=-2.0, y_min=-6.0),
                    resolution=0.2, tau_in=3, tau_out=4, dt=0.5)  # fmt: skip


def offline_windows(path, cfg: DatasetConfig):
    """The dataset builder's windows as it computed them before LocalPlanner existed: the whole
    recording's scan times known in advance, snapshot s from the last scan at or before s."""
    rec = Recording(path)
    times = rec.scan_times()
    tree = op.Octree(cfg.resolution, threads=1)
    snap_t = np.arange(times[0], times[-1] + 1e-9, cfg.dt)
    frame_of = np.searchsorted(times, snap_t + 1e-9, side="right") - 1
    windows, poses, nxt = [], [], 0
    g = cfg.grid
    for i, scan in enumerate(rec.scans()):
        pose = scan.pose
        if len(scan.points):
            pts, origin = sensor_to_world(scan.points, pose, rec.sensor_mount)
            tree.insert_point_cloud(pts, origin, max_range=cfg.max_range)
        while nxt < len(snap_t) and frame_of[nxt] == i:
            cx, cy = g.center
            c, s = math.cos(pose[2]), math.sin(pose[2])
            centre = (pose[0] + c * cx - s * cy, pose[1] + s * cx + c * cy)
            windows.append(tree.dense_window(centre, float(pose[2]), (g.rows, g.cols), g.cell,
                                             cfg.z_band))  # fmt: skip
            poses.append(np.asarray(pose, np.float64))
            nxt += 1
    return snap_t, np.asarray(windows), np.asarray(poses)


def irregular_copy(src, dst, seed=0):
    """``src`` re-written with jittered scan times and two dropped scans (a gap of 0.3 s)."""
    rec = Recording(src)
    rng = np.random.default_rng(seed)
    w = RecordingWriter(dst, source="tests.irregular", sensor_mount=rec.sensor_mount)
    scans = list(rec.scans())
    for i, sc in enumerate(scans):
        if i in (17, 18):
            continue
        t = sc.t + (rng.uniform(-0.03, 0.03) if 0 < i < len(scans) - 1 else 0.0)
        w.add_scan(Scan(float(t), sc.pose, sc.points, true_pose=sc.true_pose))
    w.finish(rec.states(), rec.route())


@pytest.fixture(scope="module")
def drive_rec(tmp_path_factory):
    root = tmp_path_factory.mktemp("lp")
    write_drive(root / "regular", 4, duration=8.0)
    irregular_copy(root / "regular", root / "irregular")
    return root


@pytest.mark.parametrize("name", ["regular", "irregular"])
def test_windows_and_route_equal_the_dataset_builder(drive_rec, name):
    path = drive_rec / name
    snap_t, windows, poses = offline_windows(path, CFG)
    samples = samples_from_recording(path, CFG)
    assert len(samples["t"]) > 5
    # every sample's τi windows and pose are the offline algorithm's, bit for bit
    for k, t in enumerate(samples["t"]):
        j = int(np.argmin(np.abs(snap_t - t)))
        assert snap_t[j] == t
        np.testing.assert_array_equal(samples["windows"][k], windows[j - CFG.tau_in + 1 : j + 1])
        np.testing.assert_array_equal(samples["pose"][k], poses[j])
    # and streaming the recording through a LocalPlanner gives the same windows and route
    rec = Recording(path)
    states = rec.states()
    states = {**states, "yaw": np.unwrap(states["yaw"])}
    planner = op.LocalPlanner(config=CFG, mount=rec.sensor_mount)
    by_time = {float(t): k for k, t in enumerate(samples["t"])}
    seen = 0
    for scan in rec.scans():
        for snap in planner.observe(scan.points, scan.pose, scan.t):
            k = by_time.get(snap.t)
            if k is None:
                continue
            np.testing.assert_array_equal(planner.windows, samples["windows"][k])
            speed = float(np.interp(snap.t, states["t"], states["v"]))
            inp = planner.plan_input(rec.route(), speed)
            np.testing.assert_array_equal(inp.route, samples["route"][k].astype(np.float32))
            np.testing.assert_allclose(
                route_points(rec.route(), snap.pose, CFG, speed), samples["route"][k], atol=1e-6
            )
            seen += 1
    assert seen == len(samples["t"])


def _planner_state(p: op.LocalPlanner):
    return (len(p.ring), p.tree.num_nodes(), p._k, p._last and p._last[0], p.misses)


def test_bad_input_is_refused_and_changes_nothing():
    p = op.LocalPlanner(config=CFG)
    pts = np.array([[3.0, 0.0, 0.5], [4.0, 1.0, 0.2]], np.float32)
    p.observe(pts, (0.0, 0.0, 0.0), 0.0)
    before = _planner_state(p)
    bad_pts = pts.copy()
    bad_pts[1, 2] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        p.observe(bad_pts, (0.0, 0.0, 0.0), 0.1)
    with pytest.raises(ValueError, match="increase"):
        p.observe(pts, (0.0, 0.0, 0.0), 0.0)  # a pose out of order
    with pytest.raises(ValueError, match="shape"):
        p.observe(pts[:, :2], (0.0, 0.0, 0.0), 0.2)
    with pytest.raises(ValueError, match="pose"):
        p.observe(pts, (0.0, np.inf, 0.0), 0.2)
    assert _planner_state(p) == before
    with pytest.raises(ValueError, match="at least two"):
        p.plan([[1.0, 2.0]], 1.0)
    with pytest.raises(ValueError, match="non-finite"):
        p.plan([[0.0, 0.0], [np.nan, 1.0]], 1.0)
    with pytest.raises(ValueError, match="unknown method"):
        op.LocalPlanner("teleport", config=CFG)
    with pytest.raises(ValueError, match="needs"):
        op.LocalPlanner("octopath", config=CFG)
    assert _planner_state(p) == before
    assert p.last_plan is None


def test_plan_frames_and_times():
    p = op.LocalPlanner("follow-route", config=CFG)
    p.observe(np.zeros((0, 3), np.float32), (2.0, 1.0, 0.5), 3.0)
    route = np.column_stack([np.linspace(0, 20, 50), np.full(50, 1.0)])
    plan = p.plan(route, 1.0)
    assert plan.warmup and not plan.failed
    np.testing.assert_allclose(plan.times, 3.0 + 0.5 * np.arange(1, 5))
    np.testing.assert_allclose(plan.world, op.planner.ego_to_world(plan.ego, plan.pose))
    # following a straight route at 1 m/s from (2, 1): the world points lie on it, 0.5 m apart
    np.testing.assert_allclose(plan.world[:, 1], 1.0, atol=1e-9)
    np.testing.assert_allclose(np.diff(plan.world[:, 0]), 0.5, atol=1e-9)
    assert set(plan.timings) == {"insert", "window", "inference", "cycle"}


def test_deadline_falls_back_to_the_last_plan_shifted():
    p = op.LocalPlanner("follow-route", config=CFG, deadline=0.05)
    route = np.column_stack([np.linspace(0, 30, 60), np.zeros(60)])
    slow = {"on": False}
    inner = p.method

    def method(inp):
        if slow["on"]:
            time.sleep(0.08)
        return inner(inp)

    p.method = method
    p.observe(np.zeros((0, 3), np.float32), (0.0, 0.0, 0.0), 0.0)
    first = p.plan(route, 1.0)
    assert not first.stale and p.misses == 0
    slow["on"] = True
    p.observe(np.zeros((0, 3), np.float32), (0.5, 0.0, 0.0), 0.5)
    late = p.plan(route, 1.0)  # ran past the deadline: returned, and counted
    assert late.late and not late.stale and p.misses == 1
    p.observe(np.zeros((0, 3), np.float32), (1.0, 0.0, 0.0), 1.0)
    stale = p.plan(route, 1.0)  # now predicted to be late: the last plan, shifted to now
    assert stale.stale and p.misses == 2
    assert stale.t == 1.0 and stale.timings["inference"] == 0.0
    np.testing.assert_allclose(stale.world, [late.at(t) for t in stale.times])
    np.testing.assert_allclose(stale.ego, op.planner.world_to_ego(stale.world, stale.pose))


def test_map_stays_bounded_on_a_long_drive():
    p = op.LocalPlanner(config=CFG, map_radius=10.0, crop_every=2.0)
    rng = np.random.default_rng(0)
    sizes = []
    for k in range(120):
        x = 1.0 * k
        pts = rng.uniform([-8, -8, 0.1], [8, 8, 1.5], (500, 3)).astype(np.float32)
        p.observe(pts, (x, 0.0, 0.0), 0.1 * k)
        sizes.append(p.tree.memory_bytes())
    assert max(sizes[60:]) < 1.5 * max(sizes[20:40])


def test_every_method_has_a_name_and_the_registry_is_checked():
    from octopath.planners import make_method

    for name in ("follow-route", "constant-motion", "hybrid-astar"):
        m = make_method(name, CFG.grid, CFG.tau_in)
        w = np.full((CFG.tau_in, CFG.grid.rows, CFG.grid.cols), -0.5, np.float32)
        route = np.column_stack([np.linspace(-1, 5, 7), np.zeros(7)]).astype(np.float32)
        inp = op.planners.PlanInput(w, route, 1.0, 0.0, CFG.grid, CFG.tau_out, CFG.dt)
        res = m(inp)
        assert isinstance(res, MethodResult) and res.points.shape == (CFG.tau_out, 2)
        # on a free window along a straight route, every method drives forward along it
        assert np.all(np.diff(res.points[:, 0]) > 0.3), name
        assert np.all(np.abs(res.points[:, 1]) < 0.3), name
    assert set(METHODS) >= {"octopath", "hybrid-astar", "regression", "neural-rrt"}

"""The evaluation: ground truth, the shared path conversion, configs, and the whole experiment
end to end at a tiny scale (its report must hold every method and every table)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import octopath as op
from octopath.evaluate.baselines import path_to_points
from octopath.evaluate.collisions import headings
from octopath.evaluate.config import config_from_dict, load_config
from octopath.grid import GridSpec


def test_ground_truth_grid_marks_the_scene_shapes():
    ep = op.Simulator("indoor", None, duration=10.0).episode(3)
    scene = ep.scene()
    cyl = scene["obstacles"]["cylinders"]
    boxes = scene["obstacles"]["boxes"]
    assert len(cyl["center"]) + len(boxes["center"]) > 0
    x0, y0, x1, y1 = scene["bounds"]
    res = 0.2
    shape = (int((y1 - y0) / res) + 1, int((x1 - x0) / res) + 1)
    (grid,) = ep.ground_truth_grid([0.0], (x0, y0), shape, res, z_band=(0.05, 3.0))
    iy, ix = np.mgrid[0 : shape[0], 0 : shape[1]]
    cx, cy = x0 + (ix + 0.5) * res, y0 + (iy + 0.5) * res
    # distance of every cell centre to every shape, in closed form
    near = np.full(grid.shape, np.inf)
    for c, r in zip(cyl["center"], cyl["radius"]):
        d = np.hypot(cx - c[0], cy - c[1]) - r
        assert grid[d < 0].all(), "every cell centre inside a pillar is occupied"
        near = np.minimum(near, d)
    for c, h, yaw in zip(boxes["center"], boxes["half_extents"], boxes["yaw"]):
        u = np.cos(yaw) * (cx - c[0]) + np.sin(yaw) * (cy - c[1])
        v = -np.sin(yaw) * (cx - c[0]) + np.cos(yaw) * (cy - c[1])
        d = np.hypot(np.maximum(np.abs(u) - h[0], 0), np.maximum(np.abs(v) - h[1], 0))
        assert grid[(np.abs(u) < h[0]) & (np.abs(v) < h[1])].all()
        near = np.minimum(near, d)
    for a, b in zip(scene["obstacles"]["walls"]["a"], scene["obstacles"]["walls"]["b"]):
        ab = np.subtract(b, a)
        t = np.clip(((cx - a[0]) * ab[0] + (cy - a[1]) * ab[1]) / (ab @ ab), 0, 1)
        near = np.minimum(near, np.hypot(cx - a[0] - t * ab[0], cy - a[1] - t * ab[1]))
    far = near > res * math.sqrt(0.5) + 1e-9  # the cell cannot touch any static shape
    actors = ep.actor_tracks([0.0])[:, 0, :2]
    for p in actors:  # nor a person or car at t = 0 (a generous radius around each)
        far &= np.hypot(cx - p[0], cy - p[1]) > 3.0
    assert grid.any() and not grid[far].any()
    with pytest.raises(ValueError):
        ep.ground_truth_grid([0.0], (x0, y0), shape, 0.0)
    with pytest.raises(ValueError):
        ep.ground_truth_grid([0.0], (math.nan, y0), shape, res)
    with pytest.raises(ValueError):
        ep.ground_truth_grid([0.0], (x0, y0), (0, 5), res)


def test_path_to_points_closed_form():
    path = np.column_stack([np.linspace(0, 4, 41), np.zeros(41)])
    pts = path_to_points(path, 1.0, 10, 0.5)
    assert np.allclose(pts[:8, 0], 0.5 * np.arange(1, 9)) and np.allclose(pts[8:, 0], 4.0)
    assert np.allclose(path_to_points(path, 0.0, 3, 0.5), 0.0)
    # an L-shaped path: arc length, not x, is what advances
    ell = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 2.0]])
    assert np.allclose(path_to_points(ell, 1.0, 2, 1.0), [[1.0, 0.0], [1.0, 1.0]])


def test_hybrid_astar_method_uses_the_local_entry_and_the_shared_conversion():
    from octopath.evaluate.methods import hybrid_astar

    g = GridSpec()
    window = -np.ones((g.rows, g.cols), np.float32)
    cls, _ = g.classes(np.array([[3.0, 0.2], [3.0, -0.2]]))
    for c in cls:  # an obstacle on the route, 3 m ahead
        r, col = divmod(int(c), g.cols)
        window[r - 2 : r + 2, col - 2 : col + 2] = 1.0
    route = np.column_stack([np.linspace(-2.0, 6.5, 15), np.zeros(15)])
    out = hybrid_astar(window[None, None], route[None], np.array([[1.0, 0.0]]), g, 10, 0.5)
    planner = op.HybridAStar(op.SkidSteer.scout2(), unknown_is_occupied=False)
    grid, origin = g.planner_grid(window)
    res = planner.plan_local(grid, origin, g.cell, route, 10, 0.5, 1.0)
    assert res and not out.failed[0]
    again = planner.plan_local(grid, origin, g.cell, route, 10, 0.5, 1.0)
    assert np.allclose(res.points, again.points)
    assert np.allclose(res.poses[0], 0.0, atol=1e-9)
    assert np.allclose(out.points[0], path_to_points(res.poses, 1.0, 10, 0.5))
    assert np.abs(out.points[0][:, 1]).max() > 0.5, "the plan leaves the route around the box"
    assert np.allclose(out.extra["goals"][0], res.goal)


def test_controllers_in_open_loop_predict_along_a_free_straight_route():
    """On a free window with a straight route, DWA's prediction is one constant command held
    over the whole τo horizon (an arc: equal chords at equal times, the speed within one
    period's acceleration of the measured one), and MPPI, started from the measured motion,
    stays on the route and keeps moving forward."""
    from octopath.evaluate.methods import controller

    g, tau, dt, v = GridSpec(), 10, 0.5, 1.0
    windows = np.zeros((1, 2, g.rows, g.cols), np.float32)
    route = np.column_stack([v * dt * np.arange(-1, tau + 1), np.zeros(tau + 2)])[None]
    motion = np.array([[v, 0.0]])
    dwa = controller("dwa", windows, route, motion, g, tau, dt)
    pts = np.vstack([[0.0, 0.0], dwa.points[0]])
    chords = np.hypot(*np.diff(pts, axis=0).T)
    assert np.allclose(chords, chords[0], rtol=1e-9) and not dwa.failed.any()
    assert v - 0.25 - 1e-9 <= chords[0] / dt <= v + 0.25 + 1e-9  # 2.5 m/s² over 0.1 s
    assert np.all(np.abs(pts[:, 1]) < 0.5) and pts[-1, 0] > 0.9 * v * tau * dt
    mppi = controller("mppi", windows, route, motion, g, tau, dt, seed=3)
    pts = mppi.points[0]
    # along the route towards its end, where the measured speed would take the robot (5 m)
    assert np.all(np.abs(pts[:, 1]) < 0.15) and np.all(np.diff(pts[:, 0]) > 0.0)
    assert 3.5 < pts[-1, 0] < 6.5
    assert mppi.extra["collision_free"].all()
    again = controller("mppi", windows, route, motion, g, tau, dt, seed=3)
    assert np.array_equal(again.points, mppi.points)  # deterministic for a seed


def test_headings_follow_the_trajectory():
    xy = np.array([[1.0, 0.0], [1.0, 1.0], [1.0, 1.0], [0.0, 1.0]])
    assert np.allclose(headings(0.0, xy), [0.0, math.pi / 2, math.pi / 2, math.pi])


def test_configs_load_and_refuse_typos():
    for name in ("demo", "full"):
        cfg = load_config(name)
        assert [s.name for s in cfg.settings] == ["streets", "indoor", "outdoor"]
    d = load_config("demo").to_dict()
    with pytest.raises(ValueError, match=r"config\.epochz: unknown key"):
        config_from_dict({**d, "epochz": 3})
    bad = dict(d)
    bad["settings"] = [{**d["settings"][0], "family": "moon"}]
    with pytest.raises(ValueError, match="unknown family"):
        config_from_dict(bad)


TINY = {
    "seed": 1,
    "duration": 10.0,
    "azimuth_step": 1.0,
    "settings": [
        {"name": "streets", "family": "streets", "train": {"city": 2}, "test": {"city": 1}},
        {"name": "indoor", "family": "indoor", "train": {"s-curve": 2}, "test": {"s-curve": 1},
         "heldout": {"straight": 1}},
    ],
    "dataset": {"resolution": 0.4, "max_range": 15.0, "tau_in": 2, "tau_out": 4,
                "grid": {"cell": 0.5, "rows": 24, "cols": 24, "x_min": -3.0, "y_min": -6.0}},
    "octopath": {"epochs": 2, "batch_size": 16, "model": {"hidden": 32, "window_embed": 16}},
    "regression": {"epochs": 2, "model": {"hidden": 32, "window_embed": 16}},
    "heatmap": {"epochs": 1},
    "ablation": {"epochs": 1, "models": [{}, {"layers": 2}], "resolutions": [0.5]},
    "beam_width": 3,
    "rrt": {"max_iterations": 60, "time_budget": 0.05},
    "hybrid_astar": {"time_budget": 0.1},
    "max_test_samples": 8,
    "plot_samples": 2,
    "workers": 1,
    "closed_loop": {"episodes": 1, "duration": 4.0,
                    "methods": ["OctoPath", "OctoPath greedy", "OctoPath masked", "Hybrid A*",
                                "Regression", "Neural RRT*", "Follow route", "DWA", "MPPI"]},
}  # fmt: skip


def test_tiny_experiment_end_to_end(tmp_path, capsys):
    pytest.importorskip("torch")
    pytest.importorskip("onnxruntime")
    from octopath.cli import main
    from octopath.evaluate.experiment import METHODS
    from octopath.sim import default_calibration

    if default_calibration() is None:
        pytest.skip("the Pandar40P calibration next to the repository is absent")
    from octopath.testing.drives import write_drive

    write_drive(tmp_path / "drive-a", 3)  # a recorded (not simulated) drive, as from a bag
    tiny = {**TINY, "recordings": {"corridor": [str(tmp_path / "drive-a")]}}
    cfg = tmp_path / "tiny.json"
    cfg.write_text(json.dumps(tiny))
    out = tmp_path / "run"
    assert main(["demo", "--config", str(cfg), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "report: " in printed
    report = (out / "report" / "report.md").read_text()
    results = json.loads((out / "report" / "results.json").read_text())
    for m in METHODS:
        assert m in report and m in printed
    sections = ("## streets", "## indoor", "## corridor", "Error against horizon",
                "Learning curves", "Ablation", "Wall time per stage", "indoor/heldout")  # fmt: skip
    for section in sections:
        assert section in report, section
    for png in ("error_vs_horizon", "learning_curves", "ablation", "trajectories_streets",
                "trajectories_indoor"):  # fmt: skip
        assert (out / "report" / f"{png}.png").stat().st_size > 1000
    assert {"DWA", "MPPI"} <= set(METHODS)  # the controllers have open-loop rows too
    for setting in ("streets", "indoor"):
        rows = results["per_setting"][setting]
        for m in ("DWA", "MPPI"):
            assert rows[m]["failure_rate"] == 0.0 and rows[m]["ade"] > 0.0
        for m in METHODS:
            assert rows[m]["rmse"] >= math.hypot(rows[m]["mean_abs_ex"], rows[m]["mean_abs_ey"])
            assert np.isfinite(rows[m]["collision_points"])
        assert "min_ade" in rows["OctoPath"]
    assert len(results["ablation"]) == 3
    # closed loop: every method drove one held-out episode per setting, beside the expert
    closed = results["closed_loop"]
    for setting in ("streets", "indoor"):
        assert f"## {setting}: closed loop" in report
        assert (out / "report" / f"closed_loop_{setting}.png").stat().st_size > 1000
        rows = closed[setting]
        assert set(rows) == {"Expert", *TINY["closed_loop"]["methods"]}
        assert rows["Expert"]["progress_pct"] == 100.0
        assert rows["Expert"]["progress"] > 1.0 and rows["Follow route"]["progress"] > 1.0
        for m, r in rows.items():
            assert r["drives"] == 1 and 0.0 <= r["success_rate"] <= 1.0, m
            assert np.isfinite(r["progress"]) and np.isfinite(r["min_clearance"]), m
            if m != "Expert":
                assert r["planning_cycles"] > 0 and np.isfinite(r["plan_ms_median"]), m
    assert report.index("closed loop") < report.index("## streets (")
    print(results["stages_seconds"])
    # one drive from the command line, recorded, and its scans re-derived by replay
    rec = tmp_path / "drive-rec"
    log = tmp_path / "drive.mcap"
    assert main(["drive", str(out), "--family", "indoor", "--seed", "5", "--method", "octopath",
                 "--mask-occupied", "--out", str(rec), "--duration", "3",
                 "--mcap", str(log)]) == 0  # fmt: skip
    printed = capsys.readouterr().out
    assert "progress" in printed and "top view" in printed and "MCAP log" in printed
    assert (tmp_path / "drive-rec-octopath.png").stat().st_size > 1000
    assert main(["replay", str(rec)]) == 0
    assert "30 scans re-derived, 30 identical" in capsys.readouterr().out
    # the same drive's MCAP log (Foxglove): one scan per recorded frame, plans on /plan
    from octopath.mcap_log import read_log

    topics: dict[str, int] = {}
    for topic, _t, _msg in read_log(log):
        topics[topic] = topics.get(topic, 0) + 1
    assert topics.get("/scan") == 30 and topics.get("/plan", 0) > 0, topics
    assert results["samples"]["corridor/recorded"] > 0  # no ground truth scene, so no collisions
    assert not np.isfinite(results["per_setting"]["corridor"]["OctoPath"]["collision_points"])
    assert json.loads((out / "config.json").read_text())["config"]["seed"] == 1
    # a second run resumes: nothing is simulated or trained again
    stamp = (out / "models" / "octopath" / "model.pt").stat().st_mtime
    assert main(["evaluate", str(cfg), str(out)]) == 0
    assert (out / "models" / "octopath" / "model.pt").stat().st_mtime == stamp
    # and another configuration is refused in the same folder
    cfg.write_text(json.dumps({**tiny, "seed": 2}))
    assert main(["evaluate", str(cfg), str(out)]) == 2
    # while a change of a later stage reuses the folder: only the evaluation is redone
    cfg.write_text(json.dumps({**tiny, "hybrid_astar": {"time_budget": 0.05}}))
    assert main(["evaluate", str(cfg), str(out)]) == 0
    assert (out / "models" / "octopath" / "model.pt").stat().st_mtime == stamp
    assert json.loads((out / "config.json").read_text())["config"]["hybrid_astar"] == {
        "time_budget": 0.05
    }

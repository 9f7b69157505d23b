"""The closed-loop stage of the experiment: every method drives held-out episodes.

Open-loop error and closed-loop driving are known to disagree for learned planners (Dauner et
al. 2023, nuPlan), so each method also *drives*: for each setting, the first
``closed_loop.episodes`` held-out drives (test scenarios first, then the held-out map) are run
again in the simulator's drive mode with the same seed — the same scene, moving actors, noisy
odometry and EKF — with the method in a :class:`~octopath.LocalPlanner` and the same
:class:`~octopath.control.TrackingController`. The expert's own drive on each seed is the
reference row. Metrics: :func:`octopath.closed_loop.drive_metrics`.

Each drive's metrics and driven path are saved under ``OUT/closed_loop/<method>/<drive>.npz``
as they finish, so a stopped run resumes.
"""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from octopath.atomic import write_atomic
from octopath.evaluate.methods import CLOSED_LOOP
from octopath.progress import progress as progress_bar

EXPERT = "Expert"


def run_planner(kind: str, cfg: Any, root: Path, dcfg: Any, mask_occupied: bool = False) -> Any:
    """The :class:`~octopath.LocalPlanner` of method ``kind`` (a LocalPlanner method name)
    with the models of run folder ``root`` and its config's method settings."""
    import octopath as op

    models = root / "models"
    model: Any = {
        "octopath": models / "octopath" / "onnx",
        "octopath-greedy": models / "octopath" / "onnx",
        "regression": models / "regression" / "regression.pt",
        "neural-rrt": models / "heatmap" / "heatmap.pt",
    }.get(kind)
    options: dict[str, Any] = {}
    if kind == "octopath":
        options = {"beam_width": cfg.beam_width, "mask_occupied": mask_occupied}
    elif kind == "hybrid-astar":
        options = cfg.hybrid_astar.kwargs()
    elif kind == "neural-rrt":
        options = cfg.rrt.kwargs()
    return op.LocalPlanner(kind, model=model, config=dcfg, **options)


def planner_for(name: str, cfg: Any, root: Path, dcfg: Any) -> Any:
    """The :class:`~octopath.LocalPlanner` of closed-loop method ``name`` for run ``root``."""
    return run_planner(CLOSED_LOOP[name], cfg, root, dcfg, name == "OctoPath masked")


def chosen_drives(cfg: Any, drives: list[Any]) -> list[Any]:
    """The held-out drives that are driven in closed loop: per setting, test then held-out
    map, the first ``closed_loop.episodes``."""
    out = []
    for s in cfg.settings:
        held = [d for d in drives if d.setting == s.name and d.group == "test"]
        held += [d for d in drives if d.setting == s.name and d.group == "heldout"]
        out += held[: cfg.closed_loop.episodes]
    return out


def _save(path: Path, metrics: dict[str, Any], xy: np.ndarray) -> None:
    buf = io.BytesIO()
    np.savez(buf, xy=xy, metrics=json.dumps(metrics, default=float))
    write_atomic(path, buf.getvalue())


def _load(path: Path) -> tuple[dict[str, Any], np.ndarray]:
    with np.load(path) as z:
        return json.loads(str(z["metrics"])), z["xy"]


def run(cfg: Any, drives: list[Any], root: Path, show: bool,
        calibration: Any = None) -> dict[str, Any]:  # fmt: skip
    """Drives every chosen episode with every method; returns ``{"drives": [...metrics],
    "paths": {(method, drive): xy}, "scenes": {drive: scene}}``."""
    import octopath as op
    from octopath.closed_loop import drive, drive_metrics, expert_drive
    from octopath.control import TrackingController
    from octopath.evaluate.config import dataset_config
    from octopath.evaluate.drives import episode_seed
    from octopath.sim import RATE_HZ, default_calibration

    cl = cfg.closed_loop
    chosen = chosen_drives(cfg, drives)
    names = list(cl.methods)
    cal = calibration or default_calibration()
    folder = root / "closed_loop"
    duration = cl.duration or cfg.duration
    dcfg = dataset_config(cfg)
    frames = round(duration * RATE_HZ)
    todo = [(m, d) for d in chosen for m in names if not (folder / m / f"{d.name}.npz").is_file()]
    bar = progress_bar(len(todo) * frames, "closed loop", show, "frame")
    planners: dict[str, Any] = {}
    sims: dict[tuple[str, str, bool], Any] = {}

    def sim_of(d: Any, lidar: bool) -> Any:
        key = (d.family, d.shape, lidar)
        if key not in sims:
            sims[key] = op.Simulator(
                d.family, cal if lidar else None, duration=duration,
                azimuth_step=cfg.azimuth_step, route_shape=d.shape,
            )  # fmt: skip
        return sims[key]

    rows, paths, scenes = [], {}, {}
    for d in chosen:
        seed = episode_seed(cfg, d)
        ex_path = folder / EXPERT / f"{d.name}.npz"
        if ex_path.is_file():
            ex_metrics, ex_xy = _load(ex_path)
        else:
            ex = expert_drive(sim_of(d, False), seed)
            ex_metrics = ex.metrics
            ex_xy = np.column_stack([ex.states["gt_x"], ex.states["gt_y"]])[::10]
            _save(ex_path, ex_metrics, ex_xy)
        ex_metrics = {**ex_metrics, "progress_pct": 100.0, "setting": d.setting,
                      "drive": d.name, "method": EXPERT}  # fmt: skip
        rows.append(ex_metrics)
        paths[(EXPERT, d.name)] = ex_xy
        scenes[d.name] = sim_of(d, False).scene(seed)
        for m in names:
            path = folder / m / f"{d.name}.npz"
            if path.is_file():
                metrics, xy = _load(path)
            else:
                if m not in planners:
                    planners[m] = planner_for(m, cfg, root, dcfg)
                ctl = TrackingController(**cl.controller)
                res = drive(
                    sim_of(d, True), seed, planners[m], ctl,
                    control_rate=cl.control_rate, on_frame=lambda _f: bar.update(1),
                )  # fmt: skip
                metrics = drive_metrics(res, ex_metrics["progress"])
                xy = np.column_stack([res.states["gt_x"], res.states["gt_y"]])[::10]
                _save(path, metrics, xy)
            metrics = {**metrics, "setting": d.setting, "drive": d.name, "method": m}
            rows.append(metrics)
            paths[(m, d.name)] = xy
    bar.close()
    return {"drives": rows, "paths": paths, "scenes": scenes, "methods": [EXPERT, *names]}


def summarise(rows: list[dict[str, Any]], methods: list[str]) -> dict[str, dict[str, Any]]:
    """Per setting and method: success rate, collisions per km, share of drives with a
    collision, progress (m, % of the expert's), route deviation, minimum clearance, jerk,
    planning latency and deadline misses."""
    out: dict[str, dict[str, Any]] = {}
    for s in dict.fromkeys(r["setting"] for r in rows):
        out[s] = {}
        for m in methods:
            rs = [r for r in rows if r["setting"] == s and r["method"] == m]
            if not rs:
                continue
            km = sum(r["distance"] for r in rs) / 1000.0
            coll = sum(r["collisions"] for r in rs)

            def mean(key: str, rs: list[dict[str, Any]] = rs) -> float:
                v = [r[key] for r in rs if r.get(key) is not None and math.isfinite(r[key])]
                return float(np.mean(v)) if v else math.nan

            out[s][m] = {
                "drives": len(rs),
                "success_rate": float(np.mean([r["success"] for r in rs])),
                "collisions_per_km": coll / km if km > 1e-3 else (math.inf if coll else 0.0),
                "collided_share": float(np.mean([r["collided"] for r in rs])),
                "progress": mean("progress"),
                "progress_pct": mean("progress_pct"),
                "mean_route_deviation": mean("mean_route_deviation"),
                "min_clearance": float(min(r["min_clearance"] for r in rs)),
                "rms_jerk": mean("rms_jerk"),
                "plan_ms_median": mean("plan_ms_median"),
                "plan_ms_p95": mean("plan_ms_p95"),
                "deadline_misses": int(sum(r.get("deadline_misses", 0) for r in rs)),
                "planning_cycles": int(sum(r.get("planning_cycles", 0) for r in rs)),
            }
    return out

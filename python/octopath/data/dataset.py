"""Self-supervised samples from recordings (paper §4.2): no manual labels.

At each sample time t the sample holds

* ``windows`` ``(τi, rows, cols)``: τi octree snapshots ``X^<t−τi,t>``, each the
  :meth:`~octopath.Octree.dense_window` of the incrementally built octree *right after the frame
  of its own time*, in the ego frame of that time. That is exactly what a robot has at run time
  (a ring buffer of its last windows), so training and serving see the same inputs, and every
  window is computed once instead of re-rendering the past map in the frame at t;
* ``route`` ``(τi + τo, 2)``: the reference route ``z_ref^<t−τi,t+τo>`` in the ego frame at t,
  as a time sequence like the inputs and outputs: the points ``v·dt`` apart along the route
  (``v`` the robot's speed at t, from odometry), from ``τi − 1`` steps behind the route point
  nearest the robot to ``τo`` ahead — where the robot would be if it followed the route at its
  current speed. Without it the network cannot know how far the robot will get (following the
  route at the mean speed instead of the current one doubles its error on our drives). With
  ``route_speed=False`` the points are a fixed ``route_spacing`` metres apart;
* ``labels`` ``(τo,)``: the driven future ``Y^<t+1,t+τo>`` (the recorded estimated poses, ``dt``
  apart) in the ego frame at t, as classes of the local grid (:class:`octopath.grid.GridSpec`);
  points outside the grid are clamped to its border and counted (``clamped``);
* ``future`` ``(τo, 2)``: the same future in metres, for RMSE;
* ``motion`` ``(2,)``: the robot's speed and yaw rate at t (for the sanity baselines).

One Parquet shard per recording, written atomically (so an interrupted build resumes by skipping
finished shards), with every parameter in the schema metadata; recordings are processed in
parallel. The split into train / validation / test (80 / 10 / 10) is by recording — never by
frame — so no test sample's neighbours are in training.
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from octopath.atomic import write_atomic
from octopath.data.inputs import DatasetConfig, rotation, route_points, sensor_to_world
from octopath.data.samples import FORMAT, VERSION, Samples, empty_arrays, load_split
from octopath.executor import Executor, LocalExecutor
from octopath.grid import world_to_ego

__all__ = [
    "DatasetConfig",
    "Samples",
    "build_dataset",
    "load_split",
    "rotation",
    "route_points",
    "samples_from_recording",
    "sensor_to_world",
]


def _pose_at(t: np.ndarray, states: dict[str, np.ndarray], keys: Sequence[str]) -> np.ndarray:
    """Poses interpolated at ``t``; ``states[keys[2]]`` must already be unwrapped."""
    yaw = states[keys[2]]
    return np.column_stack([np.interp(t, states["t"], states[keys[0]]),
                            np.interp(t, states["t"], states[keys[1]]),
                            np.interp(t, states["t"], yaw)])  # fmt: skip


def samples_from_recording(
    path: str | os.PathLike[str], cfg: DatasetConfig
) -> dict[str, np.ndarray]:
    """Every sample of one recording, as arrays with a leading sample axis."""
    from octopath.data.recording import Recording
    from octopath.planner import LocalPlanner

    rec = Recording(path)
    states = rec.states()
    if cfg.use_true_pose and "gt_x" not in states:
        raise ValueError(f"{path}: use_true_pose needs ground truth (gt_x, gt_y, gt_yaw states)")
    keys = ("gt_x", "gt_y", "gt_yaw") if cfg.use_true_pose else ("x", "y", "yaw")
    states = {**states, keys[2]: np.unwrap(states[keys[2]])}  # once, not per sample
    route = rec.route()
    grid = cfg.grid
    if len(rec.scan_times()) == 0:
        return empty_arrays(cfg)
    # The robot's own loop builds the map and the windows (octopath.LocalPlanner), so the
    # samples are exactly what it sees at run time.
    planner = LocalPlanner(config=cfg, mount=rec.sensor_mount)
    windows, poses, snap_t = [], [], []
    for scan in rec.scans():
        pose = _pose_at(np.array([scan.t]), states, keys)[0] if cfg.use_true_pose else scan.pose
        for snap in planner.observe(scan.points, pose, scan.t):
            windows.append(snap.window)
            poses.append(snap.pose)
            snap_t.append(snap.t)
    out: dict[str, list] = {k: [] for k in ("t", "pose", "windows", "route", "labels", "future",
                                            "clamped", "motion")}  # fmt: skip
    t_end = states["t"][-1]
    # Perturbed drives (octopath.Simulator's perturb_rate): a sample's future must be the
    # expert's own driving, so samples whose future holds a perturbed step are left out; the
    # ones right after a perturbation show the expert recovering.
    perturbed_t = states["t"][states["perturbed"] > 0.5] if "perturbed" in states else None
    for k in range(cfg.tau_in - 1, len(windows), cfg.stride):
        t = snap_t[k]
        if t + cfg.tau_out * cfg.dt > t_end + 1e-9:
            break
        if perturbed_t is not None and len(perturbed_t):
            i = np.searchsorted(perturbed_t, t - 1e-9)
            if i < len(perturbed_t) and perturbed_t[i] <= t + cfg.tau_out * cfg.dt + 1e-9:
                continue
        pose = poses[k]
        future_world = _pose_at(t + cfg.dt * np.arange(1, cfg.tau_out + 1), states, keys)[:, :2]
        future = world_to_ego(future_world, pose)
        labels, clamped = grid.classes(future)
        out["t"].append(t)
        out["pose"].append(pose)
        out["windows"].append(np.stack(windows[k - cfg.tau_in + 1 : k + 1]))
        speed = float(np.interp(t, states["t"], states["v"]))
        out["route"].append(route_points(route, pose, cfg, speed))
        out["labels"].append(labels)
        out["future"].append(future)
        out["clamped"].append(int(clamped.sum()))
        out["motion"].append([speed, np.interp(t, states["t"], states["omega"])])
    if not out["t"]:
        return empty_arrays(cfg)
    return {
        "t": np.asarray(out["t"], np.float64),
        "pose": np.asarray(out["pose"], np.float64),
        "windows": np.asarray(out["windows"], np.float32),
        "route": np.asarray(out["route"], np.float32),
        "labels": np.asarray(out["labels"], np.int32),
        "future": np.asarray(out["future"], np.float32),
        "clamped": np.asarray(out["clamped"], np.int32),
        "motion": np.asarray(out["motion"], np.float64),
    }


def split_of(name: str, cfg: DatasetConfig) -> str:
    """``train``, ``val`` or ``test`` for a recording, from a hash of its name and the seed."""
    h = int.from_bytes(hashlib.sha256(f"{cfg.seed}:{name}".encode()).digest()[:8], "little")
    u = h / 2**64
    train, val, _ = cfg.splits
    return "train" if u < train else "val" if u < train + val else "test"


def assign_splits(names: Sequence[str], cfg: DatasetConfig) -> dict[str, str]:
    """Splits by recording; with few recordings, every non-empty share gets at least one."""
    names = sorted(names)
    if len(names) >= 10:
        return {n: split_of(n, cfg) for n in names}
    rng = np.random.default_rng(cfg.seed)
    order = list(rng.permutation(len(names)))
    want = [s for s, share in zip(("val", "test"), cfg.splits[1:]) if share > 0]
    out = {}
    for split in want:
        if len(order) > len(want):
            out[names[order.pop()]] = split
    for i in order:
        out[names[i]] = "train"
    return out


def _shard(args: tuple[str, str, dict[str, Any], str]) -> tuple[str, int, int]:
    import polars as pl

    rec_path, shard_path, cfg_dict, split = args
    cfg = DatasetConfig.from_dict(cfg_dict)
    s = samples_from_recording(rec_path, cfg)
    n = len(s["t"])
    g = cfg.grid
    df = pl.DataFrame({
        "recording": [Path(rec_path).name] * n,
        "split": [split] * n,
        "t": s["t"],
        "pose": pl.Series(s["pose"], dtype=pl.Array(pl.Float64, 3)),
        "windows": pl.Series(s["windows"].reshape(n, -1),
                             dtype=pl.Array(pl.Float32, cfg.tau_in * g.rows * g.cols)),
        "route": pl.Series(s["route"].reshape(n, -1),
                           dtype=pl.Array(pl.Float32, 2 * (cfg.tau_in + cfg.tau_out))),
        "labels": pl.Series(s["labels"], dtype=pl.Array(pl.Int32, cfg.tau_out)),
        "future": pl.Series(s["future"].reshape(n, -1),
                            dtype=pl.Array(pl.Float32, 2 * cfg.tau_out)),
        "clamped": s["clamped"],
        "motion": pl.Series(s["motion"], dtype=pl.Array(pl.Float64, 2)),
    })  # fmt: skip
    meta = {"format": FORMAT, "version": VERSION, "config": cfg_dict, "split": split}
    write_atomic(
        shard_path,
        lambda tmp: df.write_parquet(tmp, metadata={"octopath": json.dumps(meta, sort_keys=True)}),
    )
    return Path(rec_path).name, n, int(s["clamped"].sum())


def build_dataset(
    recordings: Sequence[str | os.PathLike[str]],
    out: str | os.PathLike[str],
    cfg: DatasetConfig | None = None,
    workers: int | None = None,
    progress: bool = True,
    assign: Mapping[str, str] | None = None,
    executor: Executor | None = None,
) -> dict[str, Any]:
    """Builds (or resumes building) a dataset folder from recordings; returns its manifest.
    One task per recording runs on ``executor`` (:mod:`octopath.executor`; default: a local
    pool of ``workers`` processes, one per CPU without it).

    ``assign`` fixes the split of recordings by folder name (an experiment's held-out
    scenarios are ``test`` by design, not by chance); the others split by the config's shares.
    """
    from octopath.data.recording import Recording
    from octopath.progress import progress as progress_bar

    cfg = cfg or DatasetConfig()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    manifest_path = out / "dataset.json"
    recs = sorted({Path(r).resolve() for r in recordings})
    for r in recs:
        Recording(r)  # refuse unfinished or foreign folders before any work
    names = [r.name for r in recs]
    if len(set(names)) != len(names):
        raise ValueError("recordings must have distinct folder names")
    if manifest_path.exists():
        old = json.loads(manifest_path.read_text())
        if old.get("config") != json.loads(json.dumps(cfg.to_dict())):
            raise ValueError(f"{out} was built with other parameters; use a new folder")
    assign = dict(assign or {})
    bad = {k: v for k, v in assign.items() if v not in ("train", "val", "test") or k not in names}
    if bad:
        raise ValueError(f"`assign` must map given recordings to train/val/test, got {bad}")
    splits = {**assign_splits([n for n in names if n not in assign], cfg), **assign}
    todo = [r for r in recs if not (out / f"{r.name}.parquet").exists()]
    cfg_dict = json.loads(json.dumps(cfg.to_dict()))
    jobs = [(str(r), str(out / f"{r.name}.parquet"), cfg_dict, splits[r.name]) for r in todo]
    bar = progress_bar(len(recs), "dataset", progress, unit="recording")
    bar.update(len(recs) - len(todo))
    (executor or LocalExecutor(workers)).map(_shard, jobs, lambda _i, _r: bar.update(1))
    bar.close()
    counts = {s: 0 for s in ("train", "val", "test")}
    clamped = 0
    import polars as pl

    for r in recs:
        df = pl.read_parquet(out / f"{r.name}.parquet", columns=["split", "clamped"])
        counts[splits[r.name]] += len(df)
        clamped += int(df["clamped"].sum())
    manifest = {"format": FORMAT, "version": VERSION, "config": cfg_dict, "splits": splits,
                "samples": counts, "clamped_labels": clamped}  # fmt: skip
    write_atomic(manifest_path, json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    return manifest

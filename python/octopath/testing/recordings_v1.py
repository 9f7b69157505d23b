"""Writes format-version-1 recordings the way the version-1 writer did (points.npy,
intensity.npy, ring.npy, Parquet tables, manifest), independently of the library's writer,
so that reading and converting old recordings is tested against the old layout itself."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

import numpy as np
import polars as pl


def write_v1(path: Path, scans: Sequence[Any], states: dict[str, np.ndarray],
             route: np.ndarray, **meta: Any) -> None:  # fmt: skip
    """A version-1 recording of ``scans`` (objects with t, pose, points, and optional
    intensity, ring, true_pose, wheel_speeds, gyro)."""
    path.mkdir(parents=True)
    counts = [len(s.points) for s in scans]
    offsets = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(int) if scans else []
    zeros = np.zeros(0, np.float32)
    np.save(path / "points.npy", np.concatenate([np.asarray(s.points, np.float32) for s in scans]
                                                or [np.zeros((0, 3), np.float32)]))  # fmt: skip
    for name, dt in (("intensity", np.float32), ("ring", np.uint16)):
        cols = [np.zeros(len(s.points), dt) if getattr(s, name) is None
                else np.asarray(getattr(s, name), dt) for s in scans]  # fmt: skip
        np.save(path / f"{name}.npy", np.concatenate(cols or [zeros.astype(dt)]))
    m = {"format": "octopath-recording", "version": 1, "source": "test", "seed": None,
         "sensor": "Pandar40P", "sensor_mount": [0.0] * 6, "scenario": "", "route_id": "",
         "params": {}, **meta, "frames": len(scans), "points": int(sum(counts))}  # fmt: skip
    rows = []
    for s, off, n in zip(scans, offsets, counts):
        gt, wh = s.true_pose, s.wheel_speeds
        rows.append({"t": float(s.t), "x": float(s.pose[0]), "y": float(s.pose[1]),
                     "yaw": float(s.pose[2]),
                     **{k: None if gt is None else float(gt[i])
                        for i, k in enumerate(("gt_x", "gt_y", "gt_yaw"))},
                     "wheel_l": None if wh is None else float(wh[0]),
                     "wheel_r": None if wh is None else float(wh[1]),
                     "gyro": None if s.gyro is None else float(s.gyro),
                     "offset": int(off), "count": int(n)})  # fmt: skip
    floats = ("t", "x", "y", "yaw", "gt_x", "gt_y", "gt_yaw", "wheel_l", "wheel_r", "gyro")
    schema = {**dict.fromkeys(floats, pl.Float64), "offset": pl.Int64, "count": pl.Int64}
    md = {"octopath": json.dumps(m, sort_keys=True)}
    frames = pl.DataFrame(rows, schema=schema).with_columns(
        pl.lit(m["scenario"]).alias("scenario"), pl.lit(m["route_id"]).alias("route_id")
    )
    frames.write_parquet(path / "frames.parquet", metadata=md)
    pl.DataFrame({k: np.asarray(v, np.float64) for k, v in states.items()}).write_parquet(
        path / "states.parquet", metadata=md
    )
    pl.DataFrame({"x": route[:, 0], "y": route[:, 1]}).write_parquet(
        path / "route.parquet", metadata=md
    )
    (path / "manifest.json").write_text(json.dumps(m, indent=2, sort_keys=True) + "\n")

"""``octopath bench-latency MODEL``: the whole planning cycle, timed on this machine.

One cycle is what the robot does every LiDAR frame: insert the new scan into the octree, export
the new ego window, and predict the next τo points from the last τi windows. It is timed with
onnxruntime on the CPU and, where onnxruntime offers them, with the TensorRT and CUDA execution
providers. The scan is synthetic (40 rings × 1800 azimuths, a street-like scene) unless a PCD
file is given.
"""

from __future__ import annotations

import os
import time
from typing import Any

import numpy as np


def synthetic_scan(azimuths: int = 1800, height: float = 1.8) -> np.ndarray:
    """A Pandar40P-like scan (sensor at ``height``): ground, building fronts at ±12 m, a wall
    ring at 40 m; world-frame float32 end points."""
    el = np.radians(np.concatenate([np.linspace(15, 2, 6), np.linspace(1.67, -6, 24),
                                    np.linspace(-7, -25, 10)]))[:, None]  # fmt: skip
    az = np.linspace(0, 2 * np.pi, azimuths, endpoint=False)[None, :]
    d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el) + 0 * az], -1)
    d = d.reshape(-1, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(d[:, 2] < 0, -height / d[:, 2], np.inf)
        tw = np.where(np.abs(d[:, 1]) > 1e-9, 12.0 / np.abs(d[:, 1]), np.inf)
        t = np.minimum(t, tw)
        t = np.minimum(t, 40.0 / np.hypot(d[:, 0], d[:, 1]))
    keep = np.isfinite(t) & (t < 80)
    return (np.array([0.0, 0.0, height]) + d[keep] * t[keep, None]).astype(np.float32)


def bench_latency(model: str | os.PathLike[str], scan: str | os.PathLike[str] | None = None,
                  resolution: float | None = None, threads: int = 2,
                  iterations: int = 30, beam_width: int = 5) -> list[dict[str, Any]]:  # fmt: skip
    """Median and p95 of each part of the cycle, per execution provider."""
    import json

    import onnxruntime as ort

    import octopath as op
    from octopath.data import read_pcd
    from octopath.serve import Predictor

    points = synthetic_scan() if scan is None else read_pcd(scan).xyz()
    origin = (0.0, 0.0, 1.8) if scan is None else (0.0, 0.0, 0.0)
    rows = []
    available = ort.get_available_providers()
    for provider in ("TensorrtExecutionProvider", "CUDAExecutionProvider", "CPUExecutionProvider"):
        if provider not in available:
            continue
        chain = (
            [provider] if provider == "CPUExecutionProvider" else [provider, "CPUExecutionProvider"]
        )
        pred = Predictor(model, threads=threads, providers=chain)
        g = pred.grid
        res = resolution or float(pred.metadata.get("resolution", 0.1))
        z_band = tuple(json.loads(pred.metadata.get("z_band", "[0.15, 2.0]")))
        tree = op.Octree(res, threads=threads)
        rng = np.random.default_rng(0)
        ring = [np.zeros((g.rows, g.cols), np.float32) for _ in range(pred.tau_in)]
        n_route = pred.tau_in + pred.tau_out
        route = np.column_stack([np.linspace(-2, 7, n_route), np.zeros(n_route)])
        route = route.astype(np.float32)
        parts: dict[str, list[float]] = {"insert": [], "window": [], "predict": [], "cycle": []}
        for i in range(iterations + 3):
            jitter = points + rng.normal(0, 0.01, points.shape).astype(np.float32)
            t0 = time.perf_counter()
            tree.insert_point_cloud(jitter, origin)
            t1 = time.perf_counter()
            ring.append(tree.dense_window(g.center, 0.0, (g.rows, g.cols), g.cell, z_band))
            ring.pop(0)
            t2 = time.perf_counter()
            pred.predict(np.stack(ring), route, beam_width=beam_width)
            t3 = time.perf_counter()
            if i >= 3:  # warm-up
                for k, v in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t3 - t0)):
                    parts[k].append(1e3 * v)
        row: dict[str, Any] = {"provider": provider, "points": len(points), "resolution": res}
        for k, v in parts.items():
            row[f"{k}_ms_median"] = float(np.median(v))
            row[f"{k}_ms_p95"] = float(np.percentile(v, 95))
        rows.append(row)
    return rows


def format_rows(rows: list[dict[str, Any]]) -> str:
    """The latency table as text."""
    lines = ["provider                      insert   window  predict    cycle (median / p95 ms)"]
    for r in rows:
        cells = [f"{r[k + '_ms_median']:6.1f}/{r[k + '_ms_p95']:<6.1f}"
                 for k in ("insert", "window", "predict", "cycle")]  # fmt: skip
        lines.append(f"{r['provider']:<28}" + " ".join(cells))
    if rows:
        lines.append(f"({rows[0]['points']} points per scan at {rows[0]['resolution']} m)")
    return "\n".join(lines)

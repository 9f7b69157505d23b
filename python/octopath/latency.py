"""``octopath bench-latency MODEL``: the whole planning cycle, timed on this machine.

One cycle is what the robot does every LiDAR frame, through :class:`octopath.LocalPlanner`:
insert the new scan into the octree, export the new ego window, and predict the next τo points
from the last τi windows. It is timed with
onnxruntime on the CPU and, where onnxruntime offers them, with the TensorRT and CUDA execution
providers. The scan is :func:`octopath.scans.street_scan` (40 rings × 1800 azimuths in a
street) unless a PCD file is given.
"""

from __future__ import annotations

import os
import warnings
from typing import Any

import numpy as np

from octopath.scans import street_scan


def synthetic_scan(azimuths: int = 1800, height: float = 1.8) -> np.ndarray:
    """Deprecated: :func:`octopath.scans.street_scan`, the one synthetic street scan."""
    warnings.warn("octopath.latency.synthetic_scan is deprecated: use octopath.scans.street_scan",
                  DeprecationWarning, stacklevel=2)  # fmt: skip
    return street_scan(azimuths=azimuths, origin=(0.0, 0.0, height))


def time_cycles(planner: Any, points: np.ndarray, height: float, iterations: int,
                speed: float = 1.0, warmup: int = 3) -> dict[str, list[float]]:  # fmt: skip
    """Drives ``planner`` (a :class:`~octopath.LocalPlanner`) straight ahead at ``speed``
    through ``iterations`` planning cycles, one scan every ``dt`` (each a snapshot), the scan
    ``points`` (world frame of a sensor at ``(0, 0, height)``) moved with the robot and
    jittered by 1 cm; returns the milliseconds of each stage per cycle after ``warmup``."""
    rng = np.random.default_rng(0)
    sensor = (points - np.array([0.0, 0.0, height], np.float32)).astype(np.float32)
    dt = planner.config.dt
    mount = (0.0, 0.0, height, 0.0, 0.0, 0.0)
    route = np.column_stack([np.linspace(-10, 10 + speed * dt * (iterations + warmup), 200),
                             np.zeros(200)])  # fmt: skip
    parts: dict[str, list[float]] = {"insert": [], "window": [], "predict": [], "cycle": []}
    for i in range(iterations + warmup):
        jitter = sensor + rng.normal(0, 0.01, sensor.shape).astype(np.float32)
        t = i * dt
        planner.observe(jitter, (speed * t, 0.0, 0.0), t, mount=mount)
        plan = planner.plan(route, speed)
        if i >= warmup:
            tm = plan.timings
            for k, v in zip(parts, ("insert", "window", "inference", "cycle")):
                parts[k].append(1e3 * tm[v])
    return parts


def bench_latency(model: str | os.PathLike[str], scan: str | os.PathLike[str] | None = None,
                  resolution: float | None = None, threads: int = 2,
                  iterations: int = 30, beam_width: int = 5,
                  max_range: float | None = None) -> list[dict[str, Any]]:  # fmt: skip
    """Median and p95 of each stage of the :class:`~octopath.LocalPlanner` cycle (insert,
    window, inference, whole cycle), per execution provider."""
    from dataclasses import replace
    from pathlib import Path

    import onnxruntime as ort

    from octopath.data import read_pcd
    from octopath.planner import LocalPlanner, _config_of
    from octopath.serve import Predictor

    if not Path(model).exists():
        raise FileNotFoundError(f"{model}: no such model (an export folder or .onnx file)")
    if not isinstance(iterations, int) or iterations < 1:
        raise ValueError(f"`iterations` must be a whole number >= 1, got {iterations!r}")
    if not isinstance(threads, int) or threads < 1:
        raise ValueError(f"`threads` must be a whole number >= 1, got {threads!r}")
    points = street_scan() if scan is None else read_pcd(scan).xyz()
    height = 1.8 if scan is None else 0.0
    rows = []
    available = ort.get_available_providers()
    for provider in ("TensorrtExecutionProvider", "CUDAExecutionProvider", "CPUExecutionProvider"):
        if provider not in available:
            continue
        chain = (
            [provider] if provider == "CPUExecutionProvider" else [provider, "CPUExecutionProvider"]
        )
        pred = Predictor(model, threads=threads, providers=chain)
        cfg = _config_of(pred)
        assert cfg is not None
        cfg = replace(cfg, resolution=resolution or cfg.resolution,
                      max_range=cfg.max_range if max_range is None else max_range)  # fmt: skip
        planner = LocalPlanner("octopath", model=pred, config=cfg, beam_width=beam_width,
                               threads=threads)  # fmt: skip
        parts = time_cycles(planner, points, height, iterations)
        row: dict[str, Any] = {
            "provider": provider, "points": len(points), "resolution": cfg.resolution,
            "max_range": cfg.max_range,
        }  # fmt: skip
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
        r = rows[0]
        cut = "no max_range" if r["max_range"] < 0 else f"max_range {r['max_range']:g} m"
        lines.append(f"({r['points']} points per scan at {r['resolution']} m, {cut})")
    return "\n".join(lines)

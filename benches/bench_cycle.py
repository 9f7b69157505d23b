"""The real-time planning cycle of ``octopath.LocalPlanner`` against the hand-written cycle it
replaced (issue #13).

One cycle: one full Pandar40P-like scan (72k points, ``octopath.scans.street_scan``)
inserted, the ego window exported, and beam-5 OctoPath inference (onnxruntime, 2 threads, an
untrained model of the default size: the weights do not change the time). The robot moves
0.5 m per cycle, so every cycle maps new space. Targets: median <= 30 ms at 0.2 m and <= 50 ms
at 0.1 m on a 2-core machine. The baseline is the cycle as ``octopath bench-latency`` wrote it
before: whole rays (no ``max_range``), the same insert threads, window and inference.
"""

from __future__ import annotations

import json
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

import octopath as op
from octopath.data.dataset import DatasetConfig
from octopath.latency import time_cycles
from octopath.scans import street_scan

ITERATIONS = 20


def handwritten_cycle(pred: op.Predictor, cfg: DatasetConfig, points: np.ndarray) -> list[float]:
    """The cycle as it was written out by hand (insert, window, predict), whole rays."""
    g = cfg.grid
    tree = op.Octree(cfg.resolution, threads=2)
    ring = [np.zeros((g.rows, g.cols), np.float32) for _ in range(cfg.tau_in)]
    route = np.column_stack([np.linspace(-2, 7, cfg.tau_in + cfg.tau_out),
                             np.zeros(cfg.tau_in + cfg.tau_out)]).astype(np.float32)  # fmt: skip
    rng = np.random.default_rng(0)
    out = []
    for i in range(ITERATIONS + 3):
        x = 0.5 * i
        jitter = points + rng.normal(0, 0.01, points.shape).astype(np.float32)
        jitter[:, 0] += x
        t0 = time.perf_counter()
        tree.insert_point_cloud(jitter, (x, 0.0, 1.8))
        ring.append(tree.dense_window((x + g.center[0], g.center[1]), 0.0, (g.rows, g.cols),
                                      g.cell, cfg.z_band))  # fmt: skip
        ring.pop(0)
        pred.predict(np.stack(ring), route, beam_width=5)
        if i >= 3:
            out.append(1e3 * (time.perf_counter() - t0))
    return out


def main() -> str:
    import torch

    from octopath.nn.export import export
    from octopath.nn.model import ModelConfig, OctoPathNet

    points = street_scan()
    rows = [
        "| resolution | max_range | insert | window | inference | cycle (median / p95 ms) | "
        "hand-written cycle (ms) | speed-up | target |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as d:
        base = DatasetConfig(max_range=20.0)
        mcfg = ModelConfig()
        torch.manual_seed(0)
        model = OctoPathNet(mcfg, base.grid.origin_class()).eval()
        meta = {"model": mcfg.to_dict(), "train": {}, "start_class": base.grid.origin_class(),
                "dataset": json.loads(json.dumps(base.to_dict()))}  # fmt: skip
        torch.save({"meta": meta, "model": model.state_dict()}, Path(d) / "model.pt")
        export(Path(d) / "model.pt", Path(d) / "onnx")
        pred = op.Predictor(Path(d) / "onnx", threads=2)
        for res, target in ((0.2, 30.0), (0.1, 50.0)):
            old = handwritten_cycle(pred, replace(base, resolution=res), points)
            for max_range in (20.0, -1.0):
                cfg = replace(base, resolution=res, max_range=max_range)
                planner = op.LocalPlanner("octopath", model=pred, config=cfg, beam_width=5,
                                          threads=2)  # fmt: skip
                parts = time_cycles(planner, points, 1.8, ITERATIONS)
                med = {k: float(np.median(v)) for k, v in parts.items()}
                p95 = float(np.percentile(parts["cycle"], 95))
                cut = "none" if max_range < 0 else f"{max_range:g} m"
                ok = "met" if med["cycle"] <= target else "missed"
                rows.append(
                    f"| {res:g} m | {cut} | {med['insert']:.1f} | {med['window']:.1f} | "
                    f"{med['predict']:.1f} | {med['cycle']:.1f} / {p95:.1f} | "
                    f"{np.median(old):.1f} | {np.median(old) / med['cycle']:.2f}x | "
                    f"<= {target:g} ms: {ok} |"
                )
    rows.append("")
    rows.append(f"{len(points)} points per scan; medians of {ITERATIONS} cycles after 3 warm-up "
                "cycles; stages in ms (median).")  # fmt: skip
    return "\n".join(rows)


if __name__ == "__main__":
    print(main())

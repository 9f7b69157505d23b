"""The OctoPath network at the paper's size (64 x 64 grid, 256 units), batch 1.

onnxruntime against eager torch in the same run (greedy and beam 5; 1 and 2 threads), the whole
planning cycle at 0.1 m (insert one 72k-point scan, export one window, predict with beam 5),
training throughput (samples/s) and model size. Targets on this CPU: beam 5 <= 8 ms and greedy
<= 5 ms with 2 threads, >= 4x faster than eager torch, model < 10 MB, cycle < 30 ms.
"""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import octopath as op
from octopath.data.dataset import DatasetConfig
from octopath.nn.export import export
from octopath.nn.model import ModelConfig, OctoPathNet
from octopath.serve import Predictor
from tests.scans import street_scan


def best_ms(fn, repeats: int = 30) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(times))


def main() -> str:
    cfg = DatasetConfig()
    mcfg = ModelConfig()
    torch.manual_seed(0)
    model = OctoPathNet(mcfg, cfg.grid.origin_class()).eval()
    rows = ["| task | octopath (ms) | eager torch (ms) | speed-up |", "|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as d:
        meta = {"model": mcfg.to_dict(), "train": {}, "start_class": cfg.grid.origin_class(),
                "dataset": json.loads(json.dumps(cfg.to_dict()))}  # fmt: skip
        torch.save({"meta": meta, "model": model.state_dict()}, Path(d) / "model.pt")
        report = export(Path(d) / "model.pt", Path(d) / "onnx")
        size = report["greedy"]["bytes"] / 1e6
        rng = np.random.default_rng(0)
        w = rng.uniform(-1, 1, (cfg.tau_in, 64, 64)).astype(np.float32)
        r = rng.normal(0, 3, (cfg.tau_in + cfg.tau_out, 2)).astype(np.float32)
        tw, tr = torch.from_numpy(w[None]), torch.from_numpy(r[None])
        for threads in (1, 2):
            torch.set_num_threads(threads)
            pred = Predictor(Path(d) / "onnx", threads=threads)
            for name, width in (("greedy", 1), ("beam 5", 5)):
                ours = best_ms(lambda p=pred, k=width: p.predict(w, r, beam_width=k))
                eager = best_ms((lambda: model.greedy(tw, tr)) if width == 1 else
                                (lambda: model.beam(tw, tr, 5)))  # fmt: skip
                rows.append(f"| {name}, {threads} thread(s) | {ours:.2f} | {eager:.2f} | "
                            f"{eager / ours:.1f}x |")  # fmt: skip
        # The planning cycle: one new scan, one new window, one prediction (beam 5, 2 threads).
        tree = op.Octree(0.1, threads=2)
        scan = street_scan(0, 1800)
        tree.insert_point_cloud(scan, (0.0, 0.0, 1.8))
        ring = [w[i] for i in range(cfg.tau_in)]
        pred = Predictor(Path(d) / "onnx", threads=2)

        def cycle() -> None:
            tree.insert_point_cloud(scan, (0.0, 0.0, 1.8))
            ring.append(tree.dense_window((4.0, 0.0), 0.0, (64, 64), 0.25, cfg.z_band))
            ring.pop(0)
            pred.predict(np.stack(ring), r, beam_width=5)

        cycle_ms = best_ms(cycle, repeats=10)
    # Training throughput on random data of the real shapes.
    torch.set_num_threads(2)
    model.train()
    opt = torch.optim.Adam(model.parameters(), lr=3e-4)
    b = 64
    wb = torch.rand(b, cfg.tau_in, 64, 64) * 2 - 1
    rb = torch.randn(b, cfg.tau_in + cfg.tau_out, 2)
    yb = torch.randint(0, 4096, (b, cfg.tau_out))
    t0 = time.perf_counter()
    steps = 10
    for _ in range(steps):
        loss = torch.nn.functional.nll_loss(model(wb, rb, yb).flatten(0, 1), yb.flatten())
        opt.zero_grad()
        loss.backward()
        opt.step()
    sps = steps * b / (time.perf_counter() - t0)
    rows += ["", "| measure | value |", "|---|---|",
             f"| model size (greedy.onnx) | {size:.1f} MB |",
             f"| planning cycle (insert 72k pts @ 0.1 m + window + beam 5) | {cycle_ms:.1f} ms |",
             f"| training throughput (batch 64, 2 threads) | {sps:.0f} samples/s |"]  # fmt: skip
    return "\n".join(rows)

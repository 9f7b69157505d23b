"""Simulation + dataset throughput per core: the local process pool against Ray on the same
cores (issue #21's overhead target: under 10 %), and what that means for the full experiment
on N nodes.

Both executors run the same drives (indoor, 10 s each, the demo's LiDAR settings) and build
their dataset with the demo's dataset settings; Ray's start-up is timed on its own. The paper
estimate scales the per-core figure linearly, which holds for work with no shared state (each
task reads and writes its own files) while the shared storage keeps up.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path

DRIVES = 8
DURATION = 10.0
FULL_KM = 7.6  # configs/full.json: 190 drives of 40 s
CORES_PER_NODE = 16


def _work(executor, root: Path) -> tuple[float, float]:
    """Seconds for simulate + dataset of the benchmark's drives, and their km."""
    from octopath.data.dataset import build_dataset
    from octopath.evaluate.config import dataset_config, load_config
    from octopath.sim import simulate

    cfg = load_config("demo")
    t0 = time.perf_counter()
    runs = simulate("indoor", DRIVES, 7, root / "rec", duration=DURATION,
                    azimuth_step=cfg.azimuth_step, show_progress=False,
                    executor=executor)  # fmt: skip
    build_dataset(sorted((root / "rec").glob("indoor-*[0-9]")), root / "ds",
                  dataset_config(cfg), progress=False, executor=executor)  # fmt: skip
    return time.perf_counter() - t0, sum(r["distance"] for r in runs) / 1000.0


def main() -> str:
    from octopath.executor import LocalExecutor, RayExecutor

    cores = min(2, os.cpu_count() or 1)
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="bench-cluster-"))
    try:
        local = LocalExecutor(cores)
        t, km = _work(local, tmp / "local")
        rows.append(("local pool", t, km))
        t0 = time.perf_counter()
        ray = RayExecutor(num_cpus=cores)
        start = time.perf_counter() - t0
        t, km = _work(ray, tmp / "ray")
        rows.append(("Ray, local cluster", t, km))
        import ray as ray_module

        ray_module.shutdown()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    base = rows[0][1]
    lines = [
        f"{DRIVES} indoor drives of {DURATION:g} s, simulate + dataset on {cores} cores "
        f"(Ray's start-up, {start:.1f} s, not included)",
        "",
        "| executor | wall (s) | km | km per core-hour | overhead vs local |",
        "|---|---|---|---|---|",
    ]
    for name, t, km in rows:
        per_core = km / (t * cores / 3600.0)
        lines.append(f"| {name} | {t:.1f} | {km:.2f} | {per_core:.1f} | {t / base - 1:+.1%} |")
    per_core = rows[1][2] / (rows[1][1] * cores / 3600.0)
    lines += [
        "",
        f"Estimate from Ray's per-core figure, {CORES_PER_NODE}-core nodes (simulate + dataset "
        "only; training is torchrun's):",
        "",
        "| experiment | km | 1 node (h) | 4 nodes (h) | 16 nodes (h) |",
        "|---|---|---|---|---|",
    ]
    for name, km in (("full (configs/full.json)", FULL_KM), ("10x full", 10 * FULL_KM)):
        hours = [km / (per_core * CORES_PER_NODE * n) for n in (1, 4, 16)]
        lines.append(f"| {name} | {km:g} | " + " | ".join(f"{h:.2f}" for h in hours) + " |")
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())

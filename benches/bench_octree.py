"""The octree against OctoMap 1.10 (``octomap-python``) in the same process, on the same scans.

Insert: a 40 x 1800 street scan (Pandar40P-like beams) at 0.2 m and 0.1 m, single-threaded and
with every thread, interleaved runs, best CPU (process) time and wall time; the trees are
checked equal first. Memory: bytes per node (our allocation vs OctoMap's ``memoryUsage``).
Queries: classes of 1 M points (OctoMap's batched ``getLabels``). Dense export: a 256 x 256 x 32
window vs filling the same grid from OctoMap's bounding-box leaf iterator.
Targets: >= 15x single-thread insert at 0.1 m, <= 16 bytes per node, >= 5x dense export.
"""

from __future__ import annotations

import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import octomap

import octopath as op
from tests.scans import street_scan

ORIGIN = (0.0, 0.0, 1.8)


def timed(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return time.process_time() - c0, time.perf_counter() - w0, out


def insert_rows(points: np.ndarray, res: float, repeats: int) -> list[tuple]:
    p64 = points.astype(np.float64)
    o64 = np.asarray(ORIGIN, np.float64)
    threads = os.cpu_count() or 1
    best = {"octomap": [math.inf, math.inf], "ours 1": [math.inf, math.inf],
            f"ours {threads}": [math.inf, math.inf]}  # fmt: skip
    trees = {}
    for _ in range(repeats):  # interleaved, so load changes hit every contender alike
        for name in best:
            if name == "octomap":
                tree = octomap.OcTree(res)
                cpu, wall, _ = timed(lambda t=tree: t.insertPointCloud(p64, o64))
            else:
                tree = op.Octree(res, threads=int(name.split()[1]))
                cpu, wall, _ = timed(lambda t=tree: t.insert_point_cloud(points, ORIGIN))
            best[name] = [min(best[name][0], cpu), min(best[name][1], wall)]
            trees[name] = tree
    om = trees["octomap"]
    for name, tree in trees.items():
        if name != "octomap":
            assert tree.num_nodes() == om.size() and tree.num_leaves() == om.getNumLeafNodes()
    rows = []
    base_cpu, base_wall = best["octomap"]
    for name, (cpu, wall) in best.items():
        rows.append((f"insert {len(points)} pts @ {res} m, {name} thread(s)"
                     if name != "octomap" else f"insert {len(points)} pts @ {res} m, OctoMap",
                     cpu, wall, base_cpu / cpu, base_wall / wall))  # fmt: skip
    memory = (
        trees["ours 1"].memory_bytes() / trees["ours 1"].num_nodes(),
        om.memoryUsage() / om.size(),
    )
    return rows, memory, trees["ours 1"], om


def main() -> str:
    points = street_scan(0, 1800)
    lines = [
        "| task | CPU s | wall s | speed-up (CPU) | speed-up (wall) |",
        "|---|---|---|---|---|",
    ]
    notes = []
    for res, repeats in ((0.2, 3), (0.1, 3)):
        rows, (ours_b, om_b), ours, om = insert_rows(points, res, repeats)
        for task, cpu, wall, s_cpu, s_wall in rows:
            lines.append(f"| {task} | {cpu:.3f} | {wall:.3f} | {s_cpu:.1f}x | {s_wall:.1f}x |")
        notes.append(f"bytes per node @ {res} m: ours {ours_b:.1f}, OctoMap {om_b:.1f} "
                     f"({ours.num_nodes()} nodes)")  # fmt: skip

    # Queries on the 0.1 m trees.
    rng = np.random.default_rng(0)
    probe = rng.uniform(-40, 40, (1_000_000, 3)).astype(np.float32)
    probe[:, 2] = rng.uniform(-1, 5, len(probe))
    p64 = probe.astype(np.float64)
    c_om, w_om, labels = timed(lambda: om.getLabels(p64))
    ours.threads = 1
    c_16, w_16, ours_labels = timed(lambda: ours.classify(probe))
    assert np.array_equal(labels, ours_labels)
    c_14, w_14, _ = timed(lambda: ours.occupancy(probe, depth=14))
    lines.append(
        f"| classify 1M points, OctoMap getLabels | {c_om:.3f} | {w_om:.3f} | 1.0x | 1.0x |"
    )
    lines.append(f"| classify 1M points, ours depth 16 | {c_16:.3f} | {w_16:.3f} | "
                 f"{c_om / c_16:.1f}x | {w_om / w_16:.1f}x |")  # fmt: skip
    lines.append(f"| occupancy 1M points, ours depth 14 | {c_14:.3f} | {w_14:.3f} | "
                 f"{c_om / c_14:.1f}x | {w_om / w_14:.1f}x |")  # fmt: skip

    # Dense export: 256 x 256 x 32 cells of 0.1 m around the sensor, z in [0, 3.2).
    shape, cell, z = (256, 256, 32), 0.1, (0.0, 3.2)
    c_ours, w_ours, win = timed(lambda: ours.dense_window((0.0, 0.0), 0.0, shape, cell, z))

    def octomap_fill() -> np.ndarray:
        grid = np.zeros(shape, np.float32)
        half = shape[0] * cell / 2
        lo, hi = np.array([-half, -half, z[0]]), np.array([half, half, z[1]])
        for leaf in om.begin_leafs_bbx(lo, hi):
            x, y, zz = leaf.getCoordinate()
            r = int((half - x) / cell)
            c = int((half - y) / cell)
            s = int((zz - z[0]) / (z[1] - z[0]) * shape[2])
            if 0 <= r < shape[0] and 0 <= c < shape[1] and 0 <= s < shape[2]:
                grid[r, c, s] = max(grid[r, c, s], leaf.getValue())
        return grid

    c_om, w_om, _ = timed(octomap_fill)
    assert win.shape == shape
    lines.append(
        f"| dense 256x256x32, OctoMap leaf_bbx iterator | {c_om:.3f} | {w_om:.3f} | 1.0x | 1.0x |"
    )
    lines.append(f"| dense 256x256x32, ours dense_window, 1 thread | {c_ours:.3f} | {w_ours:.3f} | "
                 f"{c_om / c_ours:.1f}x | {w_om / w_ours:.1f}x |")  # fmt: skip
    ours.threads = os.cpu_count() or 1
    c_par, w_par, _ = timed(lambda: ours.dense_window((0.0, 0.0), 0.0, shape, cell, z))
    lines.append(f"| dense 256x256x32, ours dense_window, {ours.threads} threads | {c_par:.3f} | "
                 f"{w_par:.3f} | {c_om / c_par:.1f}x | {w_om / w_par:.1f}x |")  # fmt: skip
    return "\n".join(lines) + "\n\n" + "\n".join(f"- {n}" for n in notes)

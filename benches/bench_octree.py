"""The octree against OctoMap 1.10 (``octomap-python``) in the same process, on the same scans.

Insert, two scans: the Pandar40P-like street scan of the planning cycle
(``octopath.scans.street_scan``, sensor at 1.8 m) and a dense close-range scan (a frame of
the simulator's indoor family with the real Pandar40P calibration, sensor frame, median range
about 3 m), at 0.2 m and 0.1 m, on one and two threads; five interleaved runs, best CPU
(process) and wall time; the trees are checked equal first. Memory: bytes per node (our
allocation vs OctoMap's ``memoryUsage``). The planning-cycle figure: the street scan at 0.1 m with
``max_range = 20`` on two threads, into a fresh tree and into a map holding ten earlier scans
from nearby poses. Queries: classes of 1 M points (OctoMap's batched ``getLabels``). Dense
export: a 256 x 256 x 32 window vs filling the same grid from OctoMap's bounding-box leaf
iterator. Targets (issue 14): >= 50x at 0.1 m and >= 25x at 0.2 m on one thread for both
scans, two threads >= 1.7x one thread, <= 16 bytes per node, the cycle's insert <= 25 ms.

Machine ceiling: how much two threads can give at all here. The same independent work run
once alone and then as two copies at the same time on two threads (each copy its own full
one-thread insert into its own tree; and a pure-compute loop, SHA-256 over a buffer that fits
L1, which releases the GIL); the aggregate throughput ratio is ``2 * t_alone / t_pair`` (2.0
when the two CPUs are independent cores, about 1.0-1.3 for SMT siblings of one core). The
per-copy CPU time against the alone run shows whether each copy ran slower while sharing (SMT,
shared cache or memory) or only waited for a CPU (other load).

Wall-clock scaling means little on a loaded machine, so two threads are also compared by CPU
critical path: the calling thread's CPU time (the serial parts of an insert) plus the rest of
the process's CPU time shared among the threads, the wall time an idle machine would give.
"""

from __future__ import annotations

import hashlib
import math
import os
import statistics
import threading
import time
from pathlib import Path

import numpy as np
import octomap

import octopath as op
from octopath.scans import street_scan

STREET_ORIGIN = (0.0, 0.0, 1.8)
CALIBRATION = Path(__file__).resolve().parents[2] / "shared/data/lidar/pandar40p/Pandar40P.csv"


def dense_scan() -> np.ndarray:
    """Frame 5 of indoor episode 0 (sensor frame, float32 ``(N, 3)``)."""
    calibration = CALIBRATION
    if not calibration.exists():
        calibration = Path("/work/shared/data/lidar/pandar40p/Pandar40P.csv")
    episode = op.Simulator("indoor", calibration).episode(0)
    frame = None
    for _ in range(6):
        frame = episode.next_frame()
    assert frame is not None
    return np.ascontiguousarray(frame["points"], np.float32)


def timed(fn):
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return time.process_time() - c0, time.perf_counter() - w0, out


def insert_rows(label: str, points: np.ndarray, origin, res: float, repeats: int):
    p64 = points.astype(np.float64)
    o64 = np.asarray(origin, np.float64)
    best = {"octomap": [math.inf, math.inf], "ours 1": [math.inf, math.inf],
            "ours 2": [math.inf, math.inf]}  # fmt: skip
    trees = {}
    path = {"ours 1": math.inf, "ours 2": math.inf}  # CPU critical path of an insert
    for _ in range(repeats):  # interleaved, so load changes hit every contender alike
        for name in best:
            if name == "octomap":
                tree = octomap.OcTree(res)
                cpu, wall, _ = timed(lambda t=tree: t.insertPointCloud(p64, o64))
            else:
                threads = int(name.split()[1])
                tree = op.Octree(res, threads=threads)
                serial = time.thread_time()
                cpu, wall, _ = timed(lambda t=tree: t.insert_point_cloud(points, origin))
                # the calling thread runs the serial parts, the pool's workers the rest
                serial = time.thread_time() - serial
                path[name] = min(path[name], serial + max(cpu - serial, 0.0) / threads)
            best[name] = [min(best[name][0], cpu), min(best[name][1], wall)]
            trees[name] = tree
    om = trees["octomap"]
    for name, tree in trees.items():
        if name != "octomap":
            assert tree.num_nodes() == om.size() and tree.num_leaves() == om.getNumLeafNodes()
    rows = []
    base_cpu, base_wall = best["octomap"]
    for name, (cpu, wall) in best.items():
        task = f"insert {label} ({len(points)} pts) @ {res} m, "
        task += "OctoMap" if name == "octomap" else f"ours {name.split()[1]} thread(s)"
        rows.append((task, cpu, wall, base_cpu / cpu, base_wall / wall))
    scaling = (best["ours 1"][1] / best["ours 2"][1], path["ours 1"] / path["ours 2"])
    memory = (
        trees["ours 1"].memory_bytes() / trees["ours 1"].num_nodes(),
        om.memoryUsage() / om.size(),
    )
    return rows, scaling, memory, trees["ours 1"], om


def pair_ceiling(work, rounds: int = 7) -> tuple[list[float], list[float]]:
    """``work`` run alone, then two copies at once on two threads, interleaved ``rounds``
    times: the aggregate throughput ratios ``2 * t_alone / t_pair`` (wall) and the per-copy
    CPU time ratios (the pair's process CPU time / 2 against the alone run's)."""
    wall, cpu = [], []
    for _ in range(rounds):
        c_alone, w_alone, _ = timed(work)
        gate = threading.Barrier(2)

        def copy(gate: threading.Barrier = gate) -> None:
            gate.wait()
            work()

        def pair() -> None:
            threads = [threading.Thread(target=copy) for _ in range(2)]
            for t in threads:
                t.start()
            for t in threads:
                t.join()

        c_pair, w_pair, _ = timed(pair)
        wall.append(2 * w_alone / w_pair)
        cpu.append(c_pair / 2 / c_alone)
    return wall, cpu


def ceiling_rows(points: np.ndarray) -> list[str]:
    """The machine-ceiling table (see the module docs): the street-scan insert at 0.1 m on one
    thread (three inserts a copy) and a SHA-256 loop, median and range over the rounds."""

    def insert() -> None:
        for _ in range(3):
            op.Octree(0.1, threads=1).insert_point_cloud(points, STREET_ORIGIN)

    block = bytes(range(256)) * 128  # 32 KiB: fits L1, hashed with the GIL released

    def compute() -> None:
        for _ in range(600):
            hashlib.sha256(block).digest()

    rows = [
        "| independent work, two copies at once | throughput ratio (wall), median [range] "
        "| CPU per copy vs alone, median [range] |",
        "|---|---|---|",
    ]
    for name, work in (("street insert @ 0.1 m, 1 thread each", insert),
                       ("SHA-256 loop (pure compute)", compute)):  # fmt: skip
        wall, cpu = pair_ceiling(work)
        rows.append(f"| {name} | {statistics.median(wall):.2f}x [{min(wall):.2f}, "
                    f"{max(wall):.2f}] | {statistics.median(cpu):.2f}x [{min(cpu):.2f}, "
                    f"{max(cpu):.2f}] |")  # fmt: skip
    return rows


def critical(fn, threads: int):
    """``timed(fn)`` plus the CPU critical path (see the module docs), in seconds."""
    serial = time.thread_time()
    cpu, wall, _ = timed(fn)
    serial = time.thread_time() - serial
    return cpu, wall, serial + max(cpu - serial, 0.0) / threads


def cycle_insert_ms(points: np.ndarray, repeats: int = 15) -> dict[str, float]:
    """The planning cycle's insert (0.1 m, max_range 20, two threads): median wall, CPU (both
    threads) and CPU critical path in ms, into a fresh tree and into a map already holding ten
    nearby scans."""

    def moved(dx: float, dy: float) -> tuple[np.ndarray, tuple[float, ...]]:
        shift = np.array([dx, dy, 0.0], np.float32)
        return points + shift, tuple(float(c) for c in np.float32(STREET_ORIGIN) + shift)

    fresh = []
    for _ in range(repeats):
        tree = op.Octree(0.1, threads=2)
        fresh.append(critical(lambda t=tree: t.insert_point_cloud(points, STREET_ORIGIN, 20.0), 2))
    tree = op.Octree(0.1, threads=2)
    for k in range(10):
        tree.insert_point_cloud(*moved(0.4 * k, 0.05 * k), 20.0)
    warm = []
    for k in range(repeats):
        scan = moved(4.0 + 0.01 * k, 0.5)
        warm.append(critical(lambda s=scan: tree.insert_point_cloud(*s, 20.0), 2))

    def med(runs: list, i: int) -> float:
        return statistics.median(r[i] for r in runs) * 1e3

    out = {}
    for name, runs in (("fresh", fresh), ("warm", warm)):
        for i, kind in enumerate(("cpu", "wall", "path")):
            out[f"{name} {kind}"] = med(runs, i)
    return out


def clear_outside_note(points: np.ndarray) -> str:
    """``clear_outside`` as the runtime uses it: a 36 m drive (ten scans, 0.1 m, max_range 20),
    everything outside a 40 m box around the robot forgotten; then once per 1 m of driving."""
    tree = op.Octree(0.1, threads=2)

    def drive_to(x: float) -> None:
        shift = np.array([x, 0.0, 0.0], np.float32)
        origin = tuple(float(c) for c in np.float32(STREET_ORIGIN) + shift)
        tree.insert_point_cloud(points + shift, origin, 20.0)

    def box(x: float) -> tuple[tuple[float, ...], tuple[float, ...]]:
        return (x - 20.0, -20.0, -5.0), (x + 20.0, 20.0, 15.0)

    for k in range(10):
        drive_to(4.0 * k)
    nodes, memory = tree.num_nodes(), tree.memory_bytes()
    cpu, wall, removed = timed(lambda: tree.clear_outside(*box(36.0)))
    after = (tree.num_nodes(), tree.memory_bytes())
    steady = []
    for k in range(1, 11):
        drive_to(36.0 + k)
        steady.append(timed(lambda x=36.0 + k: tree.clear_outside(*box(x)))[:2])
    s_cpu = statistics.median(c for c, _ in steady) * 1e3
    s_wall = statistics.median(w for _, w in steady) * 1e3
    return (f"clear_outside, 40 m box after a 36 m drive: {cpu * 1e3:.1f} ms CPU "
            f"({wall * 1e3:.1f} wall), {removed} leaves removed, nodes {nodes} -> {after[0]}, "
            f"memory {memory / 2**20:.1f} -> {after[1] / 2**20:.1f} MiB; then after each 1 m "
            f"of driving: {s_cpu:.1f} ms CPU ({s_wall:.1f} wall) median, memory "
            f"{tree.memory_bytes() / 2**20:.1f} MiB after 10 m")  # fmt: skip


def main() -> str:
    lines = [
        "| task | CPU s | wall s | speed-up (CPU) | speed-up (wall) |",
        "|---|---|---|---|---|",
    ]
    notes = []
    load_start = os.getloadavg()[0]
    street = street_scan()
    scans = [("street", street, STREET_ORIGIN), ("dense indoor", dense_scan(), (0.0, 0.0, 0.0))]
    for label, points, origin in scans:
        for res, repeats in ((0.2, 5), (0.1, 5)):
            rows, scaling, (ours_b, om_b), ours, om = insert_rows(
                label, points, origin, res, repeats
            )
            for task, cpu, wall, s_cpu, s_wall in rows:
                lines.append(f"| {task} | {cpu:.3f} | {wall:.3f} | {s_cpu:.1f}x | {s_wall:.1f}x |")
            notes.append(f"{label} @ {res} m: two threads {scaling[0]:.2f}x one thread (wall), "
                         f"{scaling[1]:.2f}x by CPU critical path; "
                         f"bytes per node ours {ours_b:.1f}, OctoMap {om_b:.1f} "
                         f"({ours.num_nodes()} nodes)")  # fmt: skip
            if label == "street" and res == 0.1:
                street_tree, street_om = ours, om
    # measured right after the inserts, under the same load, so it reads beside their ratios
    ceiling = ceiling_rows(street)
    c = cycle_insert_ms(street)
    notes.append(f"planning cycle: street scan ({len(street)} pts) @ 0.1 m, max_range 20, "
                 f"2 threads (target 25 ms): into a fresh tree {c['fresh wall']:.1f} ms wall, "
                 f"{c['fresh cpu']:.1f} ms CPU, {c['fresh path']:.1f} ms CPU critical path; into "
                 f"a map of ten earlier scans {c['warm wall']:.1f} ms wall, {c['warm cpu']:.1f} "
                 f"ms CPU, {c['warm path']:.1f} ms critical path (medians)")  # fmt: skip
    notes.append(clear_outside_note(street))
    ours, om = street_tree, street_om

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
    ours.threads = 2
    c_par, w_par, _ = timed(lambda: ours.dense_window((0.0, 0.0), 0.0, shape, cell, z))
    lines.append(f"| dense 256x256x32, ours dense_window, {ours.threads} threads | {c_par:.3f} | "
                 f"{w_par:.3f} | {c_om / c_par:.1f}x | {w_om / w_par:.1f}x |")  # fmt: skip
    load_end = os.getloadavg()[0]
    notes.append(f"machine load (1-minute load average, {os.cpu_count()} logical CPUs shared "
                 f"with other work): {load_start:.1f} at the start, {load_end:.1f} at the "
                 "end")  # fmt: skip
    ceiling_head = (
        "Machine ceiling (what two threads can give here at all, the two-thread rows' bound):"
    )
    return (
        "\n".join(lines)
        + f"\n\n{ceiling_head}\n\n"
        + "\n".join(ceiling)
        + "\n\n"
        + "\n".join(f"- {n}" for n in notes)
    )

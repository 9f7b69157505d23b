"""Recordings, version 2 (range images, zstd chunks) against version 1 (float32 points.npy,
intensity.npy, ring.npy), on the same simulated drives at full Pandar40P resolution (0.2 deg,
10 Hz): size on disk, write and read speed, the dataset builder's time on each, and the
simulator with recording writes on one thread (target >= 20x real time per family, CPU time
of the process: the simulator runs serially, and CPU time is what a loaded machine distorts
least).

The simulator hands its 4 mm range units to the writer, which then only checks each point
against its cell, straight into the chunk's byte planes in a reused buffer; the write table
times that path against deriving the cells from the points (the units left out), on the same
frames in the same run.

Tried and not kept (2026-12-25, 2-CPU AMD EPYC with AVX-512, shared, load 2-4; the machine's
speed swung by 1.5-2x over minutes, so only same-run ratios count): the compact beam table of
``GridBeams`` (90 kB) in the codec instead of the 1.7 MB direction table: decode 0.13 ->
0.20 ms/frame, encode 0.45 -> 0.50-0.73 (slower: the table is read in order and prefetched);
in the simulator's loop, where the scans evict it, add_scan 0.81 -> 0.71 ms median of 9, within
the spread, not adopted. The decode compiled for AVX2 (run-time dispatch, same bits):
0.125 vs 0.128 ms/frame in Rust alone (no gain: bound by memory, about 20 GB/s of directions
and points). A full-column fast path in the writer's check (rings 0-39 of one column checked
in one branch-free pass): encode 0.33-0.45 -> 0.39-0.44 ms/frame, no gain.

Reads (open the recording, then every frame's points, touched by a sum) are timed in CPU time
too: both readers run on one thread, and on a shared machine wall time mostly measures the
neighbours. The reading table splits that up on an open recording, median of ``REPEATS``
passes over all frames: ``scan(i)`` alone (version 1 hands out views of the mapping whose
pages are not read yet, version 2 has rebuilt the points), then ``scan(i)`` with a first use
of every point (a copy, as a consumer that keeps or transforms them pays), and for version 2
the Rust chunk decode alone (CRC-32, zstd, points from ranges); the dataset builder's own time
per frame (it reads each frame once and inserts it into the planner's map; CPU time of one
run, the same run as the first table's) closes the row.

Version 1 is written by the independent old-layout writer of ``octopath.testing.recordings_v1``.
Best of ``REPEATS`` runs where timed (the machine is shared); the simulator's two columns are
the best of ``SIM_REPEATS`` runs each, taken by turns. The zstd level table compresses
the same raw range-image chunks with the ``zstandard`` package (the same C library the Rust
writer links) at levels 1-3.
"""

from __future__ import annotations

import itertools
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import octopath as op
from octopath.data import frame_store
from octopath.data.convert import folder_bytes
from octopath.data.dataset import DatasetConfig, samples_from_recording
from octopath.data.recording import LidarModel, Recording, RecordingWriter, Scan
from octopath.sim import default_calibration, record_episode
from octopath.testing.recordings_v1 import write_v1

DURATION = 5.0
REPEATS = 3
SIM_REPEATS = 5
FAMILIES = ("indoor", "streets", "outdoor")
_RUN = itertools.count()  # a fresh folder name per timed run


def _best(fn) -> float:
    walls = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        fn()
        walls.append(time.perf_counter() - t0)
    return min(walls)


def _best_cpu(fn) -> float:
    cpus = []
    for _ in range(REPEATS):
        t0 = time.process_time()
        fn()
        cpus.append(time.process_time() - t0)
    return min(cpus)


def _paired_best_cpu(a, b) -> tuple[float, float]:
    """Best CPU times of ``a`` and ``b`` over ``SIM_REPEATS`` rounds, run by turns: this
    machine's speed swings by 1.5-2x within a minute (its neighbours), and turns let both see
    the same swings, so the two columns of a row can be compared."""
    ta, tb = [], []
    for _ in range(SIM_REPEATS):
        ta.append(_once_cpu(a))
        tb.append(_once_cpu(b))
    return min(ta), min(tb)


def _once_cpu(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def _read_points(path: Path) -> float:
    """Reads every frame's points and touches them (a sum), as a consumer does."""
    rec = Recording(path)
    total = 0.0
    for s in rec.scans():
        total += float(s.points[:, 2].sum())
    return total


def _median_cpu(fn) -> float:
    cpus = []
    for _ in range(REPEATS):
        t0 = time.process_time()
        fn()
        cpus.append(time.process_time() - t0)
    return float(np.median(cpus))


def _scan_only(rec: Recording) -> None:
    for i in range(rec.num_scans):
        rec.scan(i)


def _scan_copy(rec: Recording) -> None:
    for i in range(rec.num_scans):
        np.array(rec.scan(i).points)


def _decode_only(rec: Recording) -> None:
    """The Rust part of a version 2 read: each image chunk's CRC-32, zstd and points."""
    assert rec.lidar is not None
    codec = rec.lidar.codec
    for row in rec.frames().to_dicts():
        lo = row["chunk_offset"]
        codec.decode_chunk(rec._bin[lo : lo + row["chunk_bytes"]], codec=row["codec"],
                           raw_bytes=row["raw_bytes"], crc32=row["crc32"],
                           columns=row["columns"], count=row["count"],
                           has_intensity=row["has_intensity"])  # fmt: skip


def _reading(v1: Path, v2: Path, frames: int, t_d1: float, t_d2: float) -> str:
    """One row of the reading table (ms per frame)."""
    r1, r2 = Recording(v1), Recording(v2)
    ms = [
        1e3 * _median_cpu(lambda f=f, r=r: f(r)) / frames
        for f, r in ((_scan_only, r1), (_scan_only, r2), (_scan_copy, r1), (_scan_copy, r2))
    ]
    dec = 1e3 * _median_cpu(lambda: _decode_only(r2)) / frames
    return (f"| {ms[0]:.3f} | {ms[1]:.3f} | {ms[2]:.3f} | {ms[3]:.3f} | {ms[2] / ms[3]:.2f} "
            f"| {dec:.3f} | {1e3 * t_d1 / frames:.0f} | {1e3 * t_d2 / frames:.0f} |")  # fmt: skip


def _levels(rec: Recording) -> list[tuple[int, float, float, float]]:
    """(level, MB of chunks, compress ms/frame, decompress ms/frame) over a recording's raw
    range-image chunks."""
    import zstandard

    assert rec.lidar is not None
    raws = []
    for s in rec.scans():
        rng, _ = rec.lidar.codec.encode(np.ascontiguousarray(s.points), s.ring)
        raws.append(frame_store._planes(rng))
    out = []
    for level in (1, 2, 3):
        comp = zstandard.ZstdCompressor(level=level)
        packed: list[bytes] = []
        t_c = _best(lambda comp=comp, packed=packed: packed.__setitem__(
            slice(None), [comp.compress(r) for r in raws]))  # fmt: skip
        dec = zstandard.ZstdDecompressor()
        t_d = _best(lambda dec=dec, packed=packed: [dec.decompress(p) for p in packed])
        n = len(raws)
        out.append((level, sum(map(len, packed)) / 1e6, 1e3 * t_c / n, 1e3 * t_d / n))
    return out


def main() -> str:
    if default_calibration() is None:
        return "skipped: no Pandar40P calibration next to the repository"
    cal = default_calibration()
    sizes = ["| family | frames | points/frame | v1 MB | v2 MB | smaller | v2 write ms/frame "
             "| v2 write ms/frame, cells derived | v1 read ms/frame (CPU) | v2 read ms/frame (CPU) "
             "| read v1/v2 | dataset v1 s (CPU) | dataset v2 s (CPU) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    speed = ["| family | threads | simulated s | no writes x real time "
             "| with v2 writes x real time | no writes ms/frame | with writes ms/frame |",
             "|---|---|---|---|---|---|---|"]  # fmt: skip
    reading = ["| family | v1 scan | v2 scan | v1 scan + copy | v2 scan + copy "
               "| scan + copy v1/v2 | v2 chunk decode (Rust) | dataset v1 ms/frame (CPU) "
               "| dataset v2 ms/frame (CPU) |",
               "|---|---|---|---|---|---|---|---|---|"]  # fmt: skip
    levels = ["| family | zstd level | chunks MB | compress ms/frame | decompress ms/frame |",
              "|---|---|---|---|---|"]  # fmt: skip
    cfg = DatasetConfig(stride=4)
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        for family in FAMILIES:
            sim = op.Simulator(family, cal, duration=DURATION, parallel=False)

            def bare(sim=sim) -> None:
                ep = sim.episode(1)
                while ep.next_frame() is not None:
                    pass

            t_bare, t_rec = _paired_best_cpu(bare, lambda sim=sim, family=family: record_episode(
                sim, 1, root / f"{family}-{next(_RUN)}"))  # fmt: skip
            n_frames = DURATION * 10  # 10 Hz
            speed.append(f"| {family} | 1 | {DURATION:.0f} | {DURATION / t_bare:.1f}x | "
                         f"{DURATION / t_rec:.1f}x | {1e3 * t_bare / n_frames:.2f} | "
                         f"{1e3 * t_rec / n_frames:.2f} |")  # fmt: skip
            v2 = next(root.glob(f"{family}-[0-9]*"))
            rec = Recording(v2)
            scans = list(rec.scans())
            frames, pts = len(scans), sum(len(s.points) for s in scans)
            v1 = root / f"{family}-v1"
            old = [Scan(s.t, s.pose, np.ascontiguousarray(s.points), ring=s.ring,
                        true_pose=s.true_pose, wheel_speeds=s.wheel_speeds, gyro=s.gyro)
                   for s in scans]  # fmt: skip
            write_v1(v1, old, rec.states(), rec.route())
            ep = sim.episode(1)
            raw = [f for f in iter(ep.next_frame, None)]
            lidar = LidarModel.from_calibration(cal, 0.2)
            states, route = rec.states(), rec.route()

            def write(raw=raw, lidar=lidar, family=family, states=states, route=route,
                      units: bool = True) -> None:  # fmt: skip
                w = RecordingWriter(root / f"{family}-w{next(_RUN)}", source="bench", lidar=lidar)
                for f in raw:
                    w.add_scan(
                        Scan(
                            f["t"],
                            f["estimate"][:3],
                            f["points"],
                            ring=f["ring"].astype(np.uint16),
                            column=f["column"],
                            units=f["units"] if units else None,
                        )
                    )
                w.finish(states, route)

            t_write = _best_cpu(write)
            t_derive = _best_cpu(lambda write=write: write(units=False))
            t_r1 = _best_cpu(lambda v1=v1: _read_points(v1))
            t_r2 = _best_cpu(lambda v2=v2: _read_points(v2))
            t_d1 = _once_cpu(lambda v1=v1: samples_from_recording(v1, cfg))
            t_d2 = _once_cpu(lambda v2=v2: samples_from_recording(v2, cfg))
            b1, b2 = folder_bytes(v1), folder_bytes(v2)
            for level, mb, t_c, t_d in _levels(rec):
                levels.append(f"| {family} | {level} | {mb:.2f} | {t_c:.2f} | {t_d:.2f} |")
            reading.append(f"| {family} " + _reading(v1, v2, frames, t_d1, t_d2))
            print(family, "done", file=sys.stderr, flush=True)
            sizes.append(
                f"| {family} | {frames} | {pts / frames:.0f} | {b1 / 1e6:.1f} | {b2 / 1e6:.2f} "
                f"| {b1 / b2:.1f}x | {1e3 * t_write / frames:.2f} | {1e3 * t_derive / frames:.2f} "
                f"| {1e3 * t_r1 / frames:.2f} "
                f"| {1e3 * t_r2 / frames:.2f} | {t_r1 / t_r2:.2f} | {t_d1:.2f} | {t_d2:.2f} |"
            )
    load = " ".join(f"{v:.1f}" for v in os.getloadavg())
    return "\n".join([f"Load average at the end (1, 5, 15 min): {load} on {os.cpu_count()} CPUs.",
                      "", "Size, write (CPU time), read, dataset builder (same scans, v1 against "
                      "v2):", "",
                      *sizes, "", "Simulator with recording writes (one thread, CPU time):", "",
                      *speed, "", "Reading an open recording, ms per frame (CPU, median of "
                      f"{REPEATS} passes):", "", *reading, "",
                      "zstd level of the chunks (same raw range images):", "",
                      *levels])  # fmt: skip


if __name__ == "__main__":
    print(main())

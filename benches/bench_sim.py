"""The simulator through the Python API at full Pandar40P resolution (0.2 deg, 72 000 beams per
revolution, 10 Hz), with every frame written to a recording (``octopath.sim.record_episode``),
and the same episode without writes (what the simulator itself costs).

Simulated seconds per wall-clock second on one thread (``parallel=False``) and on every core
(``parallel=True``; the scans are identical either way), and km of driving recorded per minute.
Target: >= 20x real time on the 2-core machine. Best of three runs each, with and without
writes by turns (the machine is shared).

Tried on the scan and not kept (2026-12-25, ``crates/sim/examples/scan_bench.rs``, same
checksums): gathering a column's returns on the stack and appending them once per column
instead of one push per return: 2.4 % fewer instructions (cachegrind, 529 -> 517 M for 9
scans), time 0.98-1.03x of before (paired medians of 12 interleaved runs), within the noise.
"""

from __future__ import annotations

import os
import tempfile
import time
from pathlib import Path

import octopath as op
from octopath.sim import default_calibration, record_episode

DURATION = 20.0


REPEATS = 3


def run(family: str, parallel: bool, root: Path, k: int) -> tuple[float, float, int]:
    sim = op.Simulator(family, default_calibration(), duration=DURATION, parallel=parallel)
    out = root / f"{family}-{parallel}-{k}"
    t0 = time.perf_counter()
    summary = record_episode(sim, 1, out)
    return time.perf_counter() - t0, summary["distance"], summary["points"]


def scan_only(family: str, parallel: bool) -> float:
    """Wall time of the same episode without writing (frames to NumPy only)."""
    sim = op.Simulator(family, default_calibration(), duration=DURATION, parallel=parallel)
    ep = sim.episode(1)
    t0 = time.perf_counter()
    while ep.next_frame() is not None:
        pass
    return time.perf_counter() - t0


def best(family: str, parallel: bool, root: Path) -> tuple[tuple[float, float, int], float]:
    """Best wall times of ``REPEATS`` runs with writes and without, taken by turns (the machine
    is shared, and its speed swings within a minute: turns let both see the same swings)."""
    runs, bare = [], []
    for k in range(REPEATS):
        runs.append(run(family, parallel, root, k))
        bare.append(scan_only(family, parallel))
    return min(runs), min(bare)


def main() -> str:
    if default_calibration() is None:
        return "skipped: no Pandar40P calibration next to the repository"
    threads = os.cpu_count() or 1
    lines = [
        "| family | threads | simulated s | wall s | x real time | km per minute | points/s |",
        "|---|---|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        for family in ("indoor", "streets", "outdoor"):
            for parallel in (False, True):
                (wall, dist, points), bare = best(family, parallel, Path(tmp))
                lines.append(
                    f"| {family} | {threads if parallel else 1} | {DURATION:.0f} | {wall:.2f} | "
                    f"{DURATION / wall:.1f}x | {dist / 1000 / (wall / 60):.2f} | "
                    f"{points / wall / 1e6:.2f} M |"
                )
                lines.append(
                    f"| {family}, no writes | {threads if parallel else 1} | {DURATION:.0f} | "
                    f"{bare:.2f} | {DURATION / bare:.1f}x | {dist / 1000 / (bare / 60):.2f} | "
                    f"{points / bare / 1e6:.2f} M |"
                )
    return "\n".join(lines)


if __name__ == "__main__":
    print(main())

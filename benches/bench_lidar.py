"""Pandar40P decoding throughput through the Python API, on the real capture's packets.

Whole 10 Hz revolutions (the bag's 1,439 packets, four revolutions of about 360 packets) are
pushed through :class:`octopath.PandarDecoder` and popped as NumPy arrays. The reference is the
sensor itself: one revolution arrives every 100 ms, so the real-time factor says how much
headroom one core has. Target: one revolution in well under 1 ms.
"""

from __future__ import annotations

import time
from pathlib import Path

import octopath as op
from octopath.data import rosbag

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "lidar" / "pandar40p"


def main() -> str:
    packets = [
        p for _, _, m in rosbag.iter_messages(DATA / "bag") for p in rosbag.pandar_packets(m)
    ]
    best = float("inf")
    points = revolutions = 0
    for _ in range(15):
        dec = op.PandarDecoder(DATA / "Pandar40P.csv", emit_partial=True)
        t0 = time.process_time()
        dec.push(packets)
        dec.finish()
        n_points = n_revs = 0
        while (rev := dec.pop()) is not None:
            n_points += len(rev["xyz"])
            n_revs += 1
        best = min(best, time.process_time() - t0)
        points, revolutions = n_points, n_revs
    per_rev = best / (len(packets) / 360)
    return "\n".join([
        "| task | value |", "|---|---|",
        f"| packets decoded | {len(packets)} ({revolutions} revolutions out, partial ones too) |",
        f"| time per 360-packet revolution | {per_rev * 1e3:.3f} ms |",
        f"| packets/s | {len(packets) / best:,.0f} |",
        f"| points/s | {points / best:,.0f} |",
        f"| real-time factor (100 ms per revolution) | {0.1 / per_rev:.0f}x |",
    ])  # fmt: skip

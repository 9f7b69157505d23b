#!/usr/bin/env python3
"""Extract raw UDP payloads of ``pandar_msgs/msg/PandarScan`` messages from a rosbag2 sqlite3
file into a binary fixture: repeated (u32 little-endian length, payload bytes).

Standard library only. Each ``--take MSG[:START[:END]]`` appends the packets ``START:END``
(Python slice, may be negative) of message ``MSG`` (0-based, ordered by timestamp).

The committed fixture ``pandar40p_gt_revolution.bin`` holds the 384 packets that make up the
revolution whose decoded ground truth is ``1673400149711850138.pcd`` (the cloud nebula published
while reading the 4th message: it is cut per point at spatial azimuth 0 deg, so it is mostly the
3rd message plus the last packets of the 2nd and the first of the 4th). It was made with
(from the repository root, ``shared/`` a sibling of it):

    python3 crates/lidar/tests/data/extract_packets.py \
        ../shared/data/lidar/pandar40p/bag/1673400149412331409_0.db3 \
        crates/lidar/tests/data/pandar40p_gt_revolution.bin \
        --take 1:-12 --take 2 --take 3:0:12

CDR layout of PandarScan (after the 4-byte encapsulation header; alignment is relative to the
byte after it): std_msgs/Header (int32 sec, uint32 nanosec, string frame_id = uint32 length
including the NUL + bytes), uint32 sequence length, then per PandarPacket: builtin_interfaces/Time
stamp (int32 + uint32), uint8[1500] data, uint32 size.
"""

from __future__ import annotations

import argparse
import sqlite3
import struct
import sys


def parse_scan(blob: bytes) -> list[bytes]:
    if len(blob) < 4:
        raise ValueError("message shorter than the CDR encapsulation header")
    if blob[1] not in (0x00, 0x01):
        raise ValueError(f"unknown CDR encapsulation {blob[:4].hex()}")
    endian = "<" if blob[1] == 0x01 else ">"
    body = blob[4:]
    pos = 0

    def align(n: int) -> None:
        nonlocal pos
        pos = (pos + n - 1) // n * n

    def u32() -> int:
        nonlocal pos
        align(4)
        (v,) = struct.unpack_from(endian + "I", body, pos)
        pos += 4
        return v

    u32()  # header.stamp.sec (int32, only skipped)
    u32()  # header.stamp.nanosec
    n = u32()  # frame_id length including NUL
    pos += n
    count = u32()
    packets = []
    for _ in range(count):
        u32()  # stamp.sec
        u32()  # stamp.nanosec
        data = body[pos : pos + 1500]
        if len(data) != 1500:
            raise ValueError("truncated packet buffer")
        pos += 1500
        size = u32()
        if size > 1500:
            raise ValueError(f"packet size {size} > 1500")
        packets.append(data[:size])
    return packets


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("db3")
    ap.add_argument("out")
    ap.add_argument(
        "--take",
        action="append",
        required=True,
        metavar="MSG[:START[:END]]",
        help="append packets START:END of message MSG (0-based by timestamp); repeatable",
    )
    args = ap.parse_args()
    con = sqlite3.connect(f"file:{args.db3}?mode=ro", uri=True)
    rows = con.execute("SELECT timestamp, data FROM messages ORDER BY timestamp").fetchall()
    out = []
    for spec in args.take:
        parts = spec.split(":")
        msg = int(parts[0])
        start = int(parts[1]) if len(parts) > 1 and parts[1] else None
        end = int(parts[2]) if len(parts) > 2 and parts[2] else None
        ts, blob = rows[msg]
        packets = parse_scan(blob)
        chosen = packets[start:end]
        print(f"message {msg} (timestamp {ts}): {len(packets)} packets, taking {len(chosen)}")
        out.extend(chosen)
    with open(args.out, "wb") as f:
        for p in out:
            f.write(struct.pack("<I", len(p)))
            f.write(p)
    sizes = sorted({len(p) for p in out})
    print(f"wrote {len(out)} packets (sizes {sizes}) to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

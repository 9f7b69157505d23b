"""``octopath inspect FILE``: what is inside a bag, capture, PCD, octree or recording."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from octopath.errors import FormatError


def _bag(path: Path) -> list[str]:
    from octopath.data import rosbag

    info = rosbag.inspect_bag(path)
    lines = [f"ROS 2 bag ({info.storage}): {info.path}",
             f"time span: {info.duration_s:.3f} s from {info.start_ns * 1e-9:.3f}",
             "topics:"]  # fmt: skip
    width = max((len(t.name) for t in info.topics), default=5)
    for t in info.topics:
        extra = ""
        if t.msgtype == rosbag.POINTCLOUD2:
            counts = [
                int(m.width) * int(m.height) for _, _, m in rosbag.iter_messages(path, [t.name])
            ]
            extra = f", points per message {min(counts)}-{max(counts)}" if counts else ""
        elif t.msgtype == rosbag.PANDAR_SCAN:
            counts = [len(m.packets) for _, _, m in rosbag.iter_messages(path, [t.name])]
            extra = f", packets per message {min(counts)}-{max(counts)}" if counts else ""
        lines.append(f"  {t.name:<{width}}  {t.msgtype}  {t.count} messages{extra}")
    return lines


def _pcd(path: Path) -> list[str]:
    from octopath.data import read_pcd

    cloud = read_pcd(path)
    lines = [f"PCD {cloud.version} ({cloud.data}): {path}",
             f"points: {cloud.points} ({cloud.width} x {cloud.height})",
             "fields: " + ", ".join(f"{k} {v.dtype}" for k, v in cloud.fields.items())]  # fmt: skip
    if {"x", "y", "z"} <= set(cloud.fields) and cloud.points:
        xyz = cloud.xyz()
        finite = xyz[np.isfinite(xyz).all(axis=1)]
        if len(finite):
            lo, hi = finite.min(axis=0), finite.max(axis=0)
            lines.append(f"bounds: x {lo[0]:.2f}..{hi[0]:.2f}, y {lo[1]:.2f}..{hi[1]:.2f}, "
                         f"z {lo[2]:.2f}..{hi[2]:.2f} m")  # fmt: skip
    return lines


def _capture(path: Path) -> list[str]:
    from octopath.data import pcap

    stats = pcap.CaptureStats()
    times, sizes = [], []
    for t, payload in pcap.read_udp_payloads(path, None, stats):
        times.append(t)
        sizes.append(len(payload))
    lines = [f"capture: {path}", f"records: {stats.records}, UDP datagrams: {stats.udp}"]
    if times:
        lines.append(f"time span: {times[-1] - times[0]:.3f} s")
        sizes_u, counts = np.unique(sizes, return_counts=True)
        lines.append("payload sizes: " + ", ".join(f"{s} B x {c}" for s, c in zip(sizes_u, counts)))
    if stats.skipped:
        lines.append("skipped: " + ", ".join(f"{k} x {v}" for k, v in stats.skipped.items()))
    if stats.truncated:
        lines.append("the file ends in a truncated record")
    return lines


def _octree(path: Path) -> list[str]:
    from octopath import Octree

    tree = Octree.read_bt(path) if path.suffix == ".bt" else Octree.read_ot(path)
    return [f"OctoMap {path.suffix} file: {path}", f"resolution: {tree.resolution} m",
            f"nodes: {tree.num_nodes()}, leaves: {tree.num_leaves()}, "
            f"memory here: {tree.memory_bytes() / 2**20:.1f} MiB"]  # fmt: skip


def _recording(path: Path) -> list[str]:
    from octopath.data.recording import Recording

    rec = Recording(path)
    times = rec.scan_times()
    states = rec.states()
    route = rec.route()
    length = float(np.sum(np.hypot(*np.diff(route, axis=0).T))) if len(route) > 1 else 0.0
    span = f"{times[-1] - times[0]:.1f} s" if len(times) > 1 else "-"
    points = int(rec.meta.get("points", 0))
    per = points / max(rec.num_scans, 1)
    return [f"recording (format {rec.meta['format']} v{rec.meta['version']}): {path}",
            f"source: {rec.meta.get('source')}, seed: {rec.meta.get('seed')}",
            f"scans: {rec.num_scans} over {span}, {points} points ({per:.0f} per scan)",
            f"states: {len(states['t'])} samples, columns {', '.join(states)}",
            f"route: {len(route)} points, {length:.1f} m"]  # fmt: skip


def describe(path: str | os.PathLike[str]) -> str:
    """A short human-readable summary of ``path``; raises ``FormatError`` for unknown files."""
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no such file or folder")
    if p.is_dir() and (p / "manifest.json").exists():
        lines = _recording(p)
    elif (p.is_dir() and (p / "metadata.yaml").exists()) or p.suffix in (".db3", ".mcap"):
        lines = _bag(p)
    elif p.suffix == ".pcd":
        lines = _pcd(p)
    elif p.suffix in (".pcap", ".pcapng"):
        lines = _capture(p)
    elif p.suffix in (".bt", ".ot"):
        lines = _octree(p)
    else:
        raise FormatError(f"{p}: not a bag, capture, PCD, octree or recording")
    return "\n".join(lines)

"""Hesai Pandar40 / Pandar40P packet streams from bags and captures, as whole revolutions.

The decoding itself is Rust (:class:`octopath.PandarDecoder`); this module only feeds it the
packets of a ROS 2 bag (``pandar_msgs/msg/PandarScan``) or of a pcap / pcapng capture.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Iterator

from octopath import PandarDecoder
from octopath.data import pcap, rosbag
from octopath.errors import FormatError


def bag_revolutions(
    bag: str | os.PathLike[str],
    calibration: str | os.PathLike[str],
    topic: str | None = None,
    decoder: PandarDecoder | None = None,
) -> Iterator[tuple[int, dict[str, Any]]]:
    """Yields ``(stamp ns, revolution)`` for each whole revolution of the bag's Pandar topic.

    The stamp is the header stamp of the message during which the revolution completed: the
    host's clock, which stays right when the sensor's own clock is not synchronised.
    """
    if topic is None:
        info = rosbag.inspect_bag(bag)
        topic = info.topic_of_type(rosbag.PANDAR_SCAN)
        if topic is None:
            have = sorted(t.name for t in info.topics)
            raise FormatError(f"{bag}: no {rosbag.PANDAR_SCAN} topic; the bag has {have}")
    decoder = decoder or PandarDecoder(Path(calibration))
    for _, _, msg in rosbag.iter_messages(bag, [topic]):
        decoder.push(rosbag.pandar_packets(msg))
        while (rev := decoder.pop()) is not None:
            yield rosbag.stamp_ns(msg.header), rev


def pcap_revolutions(
    capture: str | os.PathLike[str],
    calibration: str | os.PathLike[str],
    port: int = pcap.PANDAR_PORT,
    decoder: PandarDecoder | None = None,
    batch: int = 64,
) -> Iterator[tuple[float, dict[str, Any]]]:
    """Yields ``(capture time s, revolution)`` for each whole revolution of a capture."""
    decoder = decoder or PandarDecoder(Path(calibration))
    pending: list[bytes] = []
    last_t = 0.0
    for t, payload in pcap.read_udp_payloads(capture, port):
        pending.append(payload)
        last_t = t
        if len(pending) >= batch:
            decoder.push(pending)
            pending = []
            while (rev := decoder.pop()) is not None:
                yield last_t, rev
    decoder.push(pending)
    while (rev := decoder.pop()) is not None:
        yield last_t, rev

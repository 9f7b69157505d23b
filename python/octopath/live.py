"""The live Pandar40P stream: :class:`PandarStream` receives it, :func:`replay_udp` imitates it.

:class:`PandarStream` listens on a UDP port (the sensor's default 2368) and yields whole
revolutions, each stamped with the host clock when its datagrams arrived. The receive loop is
Rust (:class:`octopath.PandarReceiver`): a thread of its own blocks on the socket, decodes and
assembles without Python's interpreter lock, so nothing the consumer does (planning, writing
logs) delays it; if the consumer falls behind, the oldest waiting revolution is dropped and
counted. Bad datagrams are counted by reason and skipped, never raised. A socket timeout (no
datagram for ``timeout`` seconds) ends the iteration cleanly.

:func:`replay_udp` sends a recorded drive's packets (a ROS 2 bag of ``pandar_msgs/PandarScan``
or a pcap / pcapng capture) to a host and port at their recorded timing, scaled by ``rate``:
the test source of the receiver, and a sensor stand-in for users without one. It numbers the
datagrams with the Pandar40P's optional 4-byte UDP sequence trailer (1266-byte packets), so the
receiver counts exactly which datagrams it lost or got out of order.
"""

from __future__ import annotations

import math
import os
import socket
import struct
import time
from pathlib import Path
from typing import Any, Callable, Iterator, Sequence

from octopath import PandarReceiver
from octopath.data import pcap

PACKET_LEN = 1262
"""A Pandar40P data packet without the sequence trailer (bytes)."""
PACKET_LEN_WITH_SEQUENCE = 1266
"""With the trailing little-endian u32 UDP sequence number."""


class PandarStream:
    """Whole revolutions received live on ``host:port`` (``port=0``: the system picks one, see
    :attr:`port`). ``calibration`` is the sensor's CSV; ``min_range``, ``max_range``,
    ``cut_azimuth`` and ``emit_partial`` are :class:`~octopath.PandarDecoder`'s. ``timeout``
    (s) without a datagram ends the stream; ``queue`` revolutions wait for the consumer.

    Iterating yields revolution dicts: :meth:`octopath.PandarDecoder.pop`'s arrays and fields
    (``xyz`` in the sensor's Hesai frame, ``intensity``, ``time``, ``ring``, ``index``, ...)
    plus ``host_time`` and ``host_time_completed``, the UNIX times (``time.time()``'s clock) at
    which its first datagram and the one that completed it arrived. Use it as a context
    manager, or call :meth:`close`.
    """

    def __init__(
        self,
        calibration: str | os.PathLike[str],
        port: int = pcap.PANDAR_PORT,
        *,
        host: str = "0.0.0.0",
        timeout: float = 1.0,
        queue: int = 4,
        min_range: float = 0.3,
        max_range: float = 200.0,
        cut_azimuth: float = 0.0,
        emit_partial: bool = False,
    ) -> None:
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise ValueError(f"`port` must be a whole number in [0, 65535], got {port!r}")
        if not (isinstance(timeout, (int, float)) and math.isfinite(timeout) and timeout > 0):
            raise ValueError(f"`timeout` must be finite and > 0 (s), got {timeout!r}")
        self._rx = PandarReceiver(
            Path(calibration), port, host=host, timeout=float(timeout), queue=queue,
            min_range=min_range, max_range=max_range, cut_azimuth=cut_azimuth,
            emit_partial=emit_partial,
        )  # fmt: skip

    @property
    def port(self) -> int:
        """The UDP port listened on."""
        return int(self._rx.port)

    @property
    def ended(self) -> str | None:
        """None while the stream runs; else why it ended: ``"timeout"``, ``"stopped"`` or
        ``"error: ..."`` (revolutions may still be waiting)."""
        return self._rx.ended

    @property
    def stats(self) -> dict[str, Any]:
        """Counts: ``datagrams``; the decoder's ``packets_accepted`` and ``packets_rejected``
        (``rejected`` by reason); from the sequence numbers ``numbered``, ``lost``,
        ``out_of_order``, ``duplicates``; ``azimuth_gaps`` (losses in unnumbered streams);
        ``revolutions`` received and ``revolutions_dropped`` because the consumer fell
        behind."""
        return dict(self._rx.stats)

    def next(self, wait: float | None = None) -> dict[str, Any] | None:
        """The next revolution, waiting up to ``wait`` seconds (None: until one arrives or the
        stream ends). None when the wait elapsed or the stream is over (:attr:`ended`)."""
        if wait is not None:
            return self._rx.next(max(float(wait), 0.0))
        while True:  # in slices, so that Ctrl-C is seen
            rev = self._rx.next(0.1)
            if rev is not None or self._rx.ended is not None:
                return rev if rev is not None else self._rx.next(0.0)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        while (rev := self.next()) is not None:
            yield rev

    def close(self) -> None:
        """Stops receiving and closes the socket."""
        self._rx.stop()

    def __enter__(self) -> PandarStream:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def number_packet(payload: bytes, seq: int) -> bytes:
    """``payload`` with the Pandar40P's UDP sequence trailer set to ``seq`` (mod 2³²): appended
    to a 1262-byte packet, replacing the trailer of a 1266-byte one; other lengths unchanged."""
    tail = struct.pack("<I", seq & 0xFFFFFFFF)
    if len(payload) == PACKET_LEN:
        return bytes(payload) + tail
    if len(payload) == PACKET_LEN_WITH_SEQUENCE:
        return bytes(payload[:PACKET_LEN]) + tail
    return bytes(payload)


def recorded_packets(
    source: str | os.PathLike[str], port: int = pcap.PANDAR_PORT, topic: str | None = None
) -> list[tuple[float, bytes]]:
    """``(time s, payload)`` of every Pandar packet of a recording, in order: a ROS 2 bag (a
    folder, ``.db3`` or ``.mcap``; ``pandar_msgs/msg/PandarScan``, each packet's own stamp) or
    a pcap / pcapng capture (capture times, UDP datagrams to ``port``)."""
    from octopath.data import rosbag
    from octopath.errors import FormatError

    path = Path(source)
    if not path.exists():
        raise OSError(f"{path}: no such file or folder")
    if path.is_dir() or path.suffix in (".db3", ".mcap"):
        if topic is None:
            topic = rosbag.inspect_bag(path).topic_of_type(rosbag.PANDAR_SCAN)
            if topic is None:
                raise FormatError(f"{path}: no {rosbag.PANDAR_SCAN} topic")
        out = []
        for _, _, msg in rosbag.iter_messages(path, [topic]):
            for p, data in zip(msg.packets, rosbag.pandar_packets(msg)):
                out.append((int(p.stamp.sec) + int(p.stamp.nanosec) * 1e-9, data))
        return out
    return list(pcap.read_udp_payloads(path, port))


def replay_udp(
    source: str | os.PathLike[str] | Sequence[tuple[float, bytes]],
    port: int,
    *,
    host: str = "127.0.0.1",
    rate: float = 1.0,
    repeat: int = 1,
    number: bool = True,
    skip: Callable[[int], bool] | None = None,
) -> int:
    """Sends a recording's packets (a path for :func:`recorded_packets`, or ``(t, payload)``
    pairs) to ``host:port`` as the sensor would: at their recorded timing divided by ``rate``,
    ``repeat`` times over (each pass one packet period after the last). With ``number`` the
    datagrams carry sequence numbers 1, 2, 3, ... (:func:`number_packet`). ``skip(seq)`` true
    leaves that datagram out (its number is still used: a loss the receiver should count).
    Returns the number of datagrams sent."""
    if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
        raise ValueError(f"`rate` must be finite and > 0, got {rate!r}")
    if isinstance(repeat, bool) or not isinstance(repeat, int) or repeat < 1:
        raise ValueError(f"`repeat` must be a whole number >= 1, got {repeat!r}")
    if isinstance(port, bool) or not isinstance(port, int) or not 0 < port <= 65535:
        raise ValueError(f"`port` must be a whole number in [1, 65535], got {port!r}")
    packets = recorded_packets(source) if isinstance(source, (str, os.PathLike)) else source
    packets = list(packets)
    if not packets:
        return 0
    t0 = packets[0][0]
    offsets = [max(t - t0, 0.0) for t, _ in packets]
    period = (offsets[-1] / (len(packets) - 1)) if len(packets) > 1 else 0.0
    span = offsets[-1] + period
    sent = seq = 0
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_DGRAM) as s:
        start = time.perf_counter()
        for k in range(repeat):
            for off, (_, payload) in zip(offsets, packets):
                seq += 1
                due = start + (k * span + off) / rate
                ahead = due - time.perf_counter()
                if ahead > 0.0005:
                    time.sleep(ahead)
                if skip is not None and skip(seq):
                    continue
                s.sendto(number_packet(payload, seq) if number else payload, (host, port))
                sent += 1
    return sent

"""pcap and pcapng captures of a LiDAR's UDP stream, read and written without dependencies.

Formats: libpcap's classic file format (global header with magic ``0xA1B2C3D4`` for microsecond
or ``0xA1B23C4D`` for nanosecond stamps, either byte order) and pcapng (IETF draft
"PCAP Next Generation Dump File Format": section header, interface description, enhanced and
simple packet blocks). Link layers: Ethernet (with 802.1Q tags), raw IP, Linux cooked (SLL and
SLL2). Only unfragmented UDP over IPv4 or IPv6 is returned; the rest is counted and skipped.
"""

from __future__ import annotations

import os
import struct
from dataclasses import dataclass, field
from pathlib import Path
from typing import BinaryIO, Iterable, Iterator

from octopath.atomic import write_atomic
from octopath.errors import FormatError

PANDAR_PORT = 2368
"""The Pandar40P's default destination port for point-cloud packets."""

_ETHERNET, _RAW, _RAW_IPV4, _SLL, _SLL2 = 1, 101, 228, 113, 276


@dataclass
class CaptureStats:
    """What reading a capture met."""

    records: int = 0
    udp: int = 0
    skipped: dict[str, int] = field(default_factory=dict)
    truncated: bool = False

    def skip(self, reason: str) -> None:
        self.skipped[reason] = self.skipped.get(reason, 0) + 1


def _ip_payload(frame: bytes, linktype: int) -> tuple[int, bytes] | None:
    """The (ethertype, network-layer bytes) of a link-layer frame."""
    if linktype == _ETHERNET:
        if len(frame) < 14:
            return None
        ethertype, offset = struct.unpack_from("!H", frame, 12)[0], 14
        while ethertype in (0x8100, 0x88A8) and len(frame) >= offset + 4:  # VLAN tags
            ethertype = struct.unpack_from("!H", frame, offset + 2)[0]
            offset += 4
        return ethertype, frame[offset:]
    if linktype in (_RAW, _RAW_IPV4):
        if not frame:
            return None
        return (0x0800 if frame[0] >> 4 == 4 else 0x86DD), frame
    if linktype == _SLL and len(frame) >= 16:
        return struct.unpack_from("!H", frame, 14)[0], frame[16:]
    if linktype == _SLL2 and len(frame) >= 20:
        return struct.unpack_from("!H", frame, 0)[0], frame[20:]
    return None


def _udp(frame: bytes, linktype: int, stats: CaptureStats) -> tuple[int, bytes] | None:
    """The (destination port, payload) of a UDP datagram in a frame, or None (counted)."""
    ip = _ip_payload(frame, linktype)
    if ip is None:
        stats.skip("unsupported link layer")
        return None
    ethertype, packet = ip
    if ethertype == 0x0800 and len(packet) >= 20:
        ihl = (packet[0] & 0x0F) * 4
        if packet[9] != 17:
            stats.skip("not UDP")
            return None
        if struct.unpack_from("!H", packet, 6)[0] & 0x3FFF:
            stats.skip("IP fragment")
            return None
        udp = packet[ihl:]
    elif ethertype == 0x86DD and len(packet) >= 40:
        if packet[6] != 17:
            stats.skip("not UDP")
            return None
        udp = packet[40:]
    else:
        stats.skip("not IP")
        return None
    if len(udp) < 8:
        stats.skip("truncated UDP header")
        return None
    port, length = struct.unpack_from("!2xHH", udp, 0)
    if length < 8 or length > len(udp):
        stats.skip("truncated UDP payload")
        return None
    return port, udp[8:length]


def _read_pcap(f: BinaryIO, head: bytes, stats: CaptureStats) -> Iterator[tuple[float, int, bytes]]:
    magic = head[:4]
    order = {b"\xd4\xc3\xb2\xa1": "<", b"\xa1\xb2\xc3\xd4": ">",
             b"\x4d\x3c\xb2\xa1": "<", b"\xa1\xb2\x3c\x4d": ">"}[magic]  # fmt: skip
    scale = 1e-9 if magic in (b"\x4d\x3c\xb2\xa1", b"\xa1\xb2\x3c\x4d") else 1e-6
    rest = f.read(20)
    if len(rest) < 20:
        raise FormatError("truncated pcap global header")
    linktype = struct.unpack(order + "I", rest[16:20])[0] & 0x0FFFFFFF
    while True:
        rec = f.read(16)
        if not rec:
            return
        if len(rec) < 16:
            stats.truncated = True
            return
        sec, frac, incl, _ = struct.unpack(order + "4I", rec)
        if incl > 1 << 18:
            raise FormatError(f"pcap record {stats.records} claims {incl} bytes; corrupt file")
        data = f.read(incl)
        if len(data) < incl:
            stats.truncated = True
            return
        stats.records += 1
        yield sec + frac * scale, linktype, data


def _read_pcapng(f: BinaryIO, stats: CaptureStats) -> Iterator[tuple[float, int, bytes]]:
    order = "<"
    interfaces: list[tuple[int, float]] = []
    while True:
        head = f.read(8)
        if len(head) < 8:
            stats.truncated = bool(head)
            return
        if head[:4] == b"\x0a\x0d\x0d\x0a":  # section header: its magic sets the byte order
            bom = f.read(4)
            if bom not in (b"\x4d\x3c\x2b\x1a", b"\x1a\x2b\x3c\x4d"):
                raise FormatError("pcapng section header without a byte-order magic")
            order = "<" if bom == b"\x4d\x3c\x2b\x1a" else ">"
            btype, length = 0x0A0D0D0A, struct.unpack(order + "I", head[4:8])[0]
            prefix, interfaces = bom, []
        else:
            btype, length = struct.unpack(order + "2I", head)
            prefix = b""
        if length < 12 or length % 4 or length > 1 << 24:
            raise FormatError(f"pcapng block of length {length}; corrupt file")
        body = prefix + f.read(length - 8 - len(prefix))
        if len(body) < length - 8:
            stats.truncated = True
            return
        body = body[:-4]  # the block's trailing copy of its length
        if btype == 1 and len(body) >= 8:  # interface description
            linktype, scale, opt = struct.unpack(order + "H", body[:2])[0], 1e-6, 8
            while opt + 4 <= len(body):
                code, olen = struct.unpack(order + "HH", body[opt : opt + 4])
                if code == 0:
                    break
                if code == 9 and olen >= 1 and opt + 4 < len(body):  # if_tsresol
                    v = body[opt + 4]
                    scale = 2.0 ** -(v & 0x7F) if v & 0x80 else 10.0**-v
                opt += 4 + (olen + 3) // 4 * 4
            interfaces.append((linktype, scale))
        elif btype == 6 and len(body) >= 20:  # enhanced packet
            iface, hi, lo, cap = struct.unpack(order + "4I", body[:16])
            if iface < len(interfaces) and 20 + cap <= len(body):
                linktype, scale = interfaces[iface]
                stats.records += 1
                yield ((hi << 32) | lo) * scale, linktype, body[20 : 20 + cap]
            else:
                stats.skip("bad enhanced packet block")
        elif btype == 3 and len(body) >= 4 and interfaces:  # simple packet
            stats.records += 1
            yield 0.0, interfaces[0][0], body[4:]


def _naming(records: Iterator[tuple[float, int, bytes]], path: str | os.PathLike[str]
            ) -> Iterator[tuple[float, int, bytes]]:  # fmt: skip
    """The records, with the file's name put in front of a format error."""
    try:
        yield from records
    except FormatError as e:
        raise FormatError(f"{path}: {e}") from None


def read_udp_payloads(
    path: str | os.PathLike[str], port: int | None = PANDAR_PORT, stats: CaptureStats | None = None
) -> Iterator[tuple[float, bytes]]:
    """Yields ``(capture time s, UDP payload)`` for datagrams to ``port`` (None: any port)."""
    stats = stats if stats is not None else CaptureStats()
    with Path(path).open("rb") as f:
        head = f.read(8)
        if head[:4] in (b"\xd4\xc3\xb2\xa1", b"\xa1\xb2\xc3\xd4", b"\x4d\x3c\xb2\xa1",
                        b"\xa1\xb2\x3c\x4d"):  # fmt: skip
            f.seek(4)
            records = _read_pcap(f, head[:4], stats)
        elif head[:4] == b"\x0a\x0d\x0d\x0a":
            f.seek(0)
            records = _read_pcapng(f, stats)
        else:
            raise FormatError(f"{path}: neither pcap nor pcapng (magic {head[:4].hex()})")
        for t, linktype, frame in _naming(records, path):
            udp = _udp(frame, linktype, stats)
            if udp is None:
                continue
            if port is not None and udp[0] != port:
                stats.skip("other port")
                continue
            stats.udp += 1
            yield t, udp[1]


def write_pcap(
    path: str | os.PathLike[str],
    payloads: Iterable[tuple[float, bytes]],
    port: int = PANDAR_PORT,
    src: str = "192.168.1.201",
    dst: str = "255.255.255.255",
) -> None:
    """Writes UDP payloads as an Ethernet/IPv4 pcap (microsecond stamps), atomically."""

    def ip(a: str) -> bytes:
        return bytes(int(x) for x in a.split("."))

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            f.write(struct.pack("<IHHiIII", 0xA1B2C3D4, 2, 4, 0, 0, 65535, _ETHERNET))
            for ident, (t, payload) in enumerate(payloads):
                udp = struct.pack("!HHHH", 10000, port, 8 + len(payload), 0) + payload
                header = struct.pack("!BBHHHBBH4s4s", 0x45, 0, 20 + len(udp), ident & 0xFFFF,
                                     0x4000, 64, 17, 0, ip(src), ip(dst))  # fmt: skip
                csum = sum(struct.unpack("!10H", header))
                csum = (csum & 0xFFFF) + (csum >> 16)
                csum = ~((csum & 0xFFFF) + (csum >> 16)) & 0xFFFF
                header = header[:10] + struct.pack("!H", csum) + header[12:]
                frame = b"\xff" * 6 + b"\x00\x11\x22\x33\x44\x55" + b"\x08\x00" + header + udp
                sec = int(t)
                usec = min(round((t - sec) * 1e6), 999_999)
                f.write(struct.pack("<4I", sec, usec, len(frame), len(frame)) + frame)

    write_atomic(path, write)

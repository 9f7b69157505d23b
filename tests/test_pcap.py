"""pcap / pcapng captures: packets of the real bag written out and read back."""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from octopath.data import pcap, rosbag
from octopath.errors import FormatError


@pytest.fixture(scope="module")
def real_packets(pandar_dir: Path) -> list[tuple[float, bytes]]:
    (_, _, scan), *_ = [m for m in rosbag.iter_messages(pandar_dir / "bag")][3:]
    stamps = [p.stamp.sec + p.stamp.nanosec * 1e-9 for p in scan.packets]
    return list(zip(stamps, rosbag.pandar_packets(scan)))


def _pcapng(packets: list[tuple[float, bytes]], big_endian: bool = False) -> bytes:
    """A pcapng written from the spec: SHB, an IDB with ns resolution, EPBs (Ethernet/IPv4)."""
    o = ">" if big_endian else "<"

    def block(btype: int, body: bytes) -> bytes:
        body += b"\0" * (-len(body) % 4)
        n = len(body) + 12
        return struct.pack(o + "II", btype, n) + body + struct.pack(o + "I", n)

    out = block(0x0A0D0D0A, struct.pack(o + "IHHq", 0x1A2B3C4D, 1, 0, -1))
    tsresol = struct.pack(o + "HH", 9, 1) + b"\x09\0\0\0" + struct.pack(o + "HH", 0, 0)
    out += block(1, struct.pack(o + "HHI", 1, 0, 0) + tsresol)
    for t, payload in packets:
        udp = struct.pack("!HHHH", 10000, 2368, 8 + len(payload), 0) + payload
        ip = struct.pack("!BBHHHBBH4s4s", 0x45, 0, 20 + len(udp), 0, 0, 64, 17, 0,
                         b"\xc0\xa8\x01\xc9", b"\xff\xff\xff\xff")  # fmt: skip
        frame = b"\xff" * 6 + b"\x02" * 6 + b"\x08\x00" + ip + udp
        ns = round(t * 1e9)
        out += block(6, struct.pack(o + "5I", 0, ns >> 32, ns & 0xFFFFFFFF, len(frame),
                                    len(frame)) + frame)  # fmt: skip
    return out


def test_pcap_round_trip_of_the_real_packets(tmp_path: Path, real_packets):
    path = tmp_path / "scan.pcap"
    pcap.write_pcap(path, real_packets)
    stats = pcap.CaptureStats()
    back = list(pcap.read_udp_payloads(path, stats=stats))
    assert [p for _, p in back] == [p for _, p in real_packets]
    assert all(abs(a - b) < 1e-6 for (a, _), (b, _) in zip(back, real_packets))
    assert stats.udp == stats.records == 360 and not stats.truncated
    assert list(pcap.read_udp_payloads(path, port=9999)) == []


@pytest.mark.parametrize("big_endian", [False, True])
def test_pcapng_is_read(tmp_path: Path, real_packets, big_endian: bool):
    path = tmp_path / "scan.pcapng"
    path.write_bytes(_pcapng(real_packets[:50], big_endian))
    back = list(pcap.read_udp_payloads(path))
    assert [p for _, p in back] == [p for _, p in real_packets[:50]]
    assert all(abs(a - b) < 1e-6 for (a, _), (b, _) in zip(back, real_packets))


def test_truncated_and_foreign_files(tmp_path: Path, real_packets):
    path = tmp_path / "scan.pcap"
    pcap.write_pcap(path, real_packets[:10])
    raw = path.read_bytes()
    cut = tmp_path / "cut.pcap"
    cut.write_bytes(raw[:-100])
    stats = pcap.CaptureStats()
    assert len(list(pcap.read_udp_payloads(cut, stats=stats))) == 9
    assert stats.truncated
    ng = tmp_path / "cut.pcapng"
    ng.write_bytes(_pcapng(real_packets[:10])[:-7])
    stats = pcap.CaptureStats()
    assert len(list(pcap.read_udp_payloads(ng, stats=stats))) == 9 and stats.truncated
    foreign = tmp_path / "x.pcap"
    foreign.write_bytes(b"not a capture at all")
    with pytest.raises(FormatError, match="neither pcap nor pcapng"):
        list(pcap.read_udp_payloads(foreign))
    huge = tmp_path / "huge.pcap"
    huge.write_bytes(raw[:24] + struct.pack("<4I", 0, 0, 2**31, 2**31))
    with pytest.raises(FormatError, match="corrupt"):
        list(pcap.read_udp_payloads(huge))

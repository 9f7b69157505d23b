"""Seeded, bounded mutation tests of the Python readers and the experiment config (issue 15):
every mutant is read or refused with ``FormatError`` / ``ValueError`` / ``OSError`` naming
its file or key path, and nothing else escapes. Deterministic: the same seeds give the same
cases on every run."""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest

from octopath.data.pcap import read_udp_payloads, write_pcap
from octopath.data.pcd import read_pcd, write_pcd
from octopath.errors import FormatError

from .mutate import mutate_bytes, mutate_numbers, mutate_tree

EXPECTED = (FormatError, ValueError, OSError, MemoryError)


def _run_cases(cases: list[bytes], path: Path, read: Callable[[Path], Any],
               named: Callable[[BaseException], bool]) -> dict[str, int]:  # fmt: skip
    """Writes each case to ``path`` and reads it; returns the outcome counts. A crash (any
    other exception) or an error that does not name what it refuses fails the test, with the
    case's index."""
    outcomes: dict[str, int] = {}
    failures = []
    for i, data in enumerate(cases):
        path.write_bytes(data)
        try:
            read(path)
            kind = "read"
        except EXPECTED as e:
            kind = type(e).__name__
            if not named(e):
                failures.append(f"case {i}: {e!r} does not name its file")
        except Exception as e:  # a crash: report the case
            kind = "crash"
            failures.append(f"case {i}: {type(e).__name__}: {e}")
        outcomes[kind] = outcomes.get(kind, 0) + 1
    assert not failures, f"{len(failures)} of {len(cases)} cases:\n" + "\n".join(failures[:12])
    return outcomes


# -- PCD ---------------------------------------------------------------------------------------


def _pcd_seed(path: Path, binary: bool) -> bytes:
    rng = np.random.default_rng(0)
    n = 8
    fields = {"x": rng.normal(size=n).astype(np.float32), "y": rng.normal(size=n).astype("f4"),
              "z": rng.normal(size=n).astype("f4"), "intensity": rng.integers(0, 255, n, "u1"),
              "ring": rng.integers(0, 40, n, "u2"), "t": rng.random(n),
              "rgb": rng.integers(0, 255, (n, 3), "u1"), "id": rng.integers(-9, 9, n)}  # fmt: skip
    write_pcd(path, fields, binary=binary)
    return path.read_bytes()


@pytest.mark.parametrize("binary", [False, True])
def test_fuzz_pcd(tmp_path: Path, binary: bool):
    seed = _pcd_seed(tmp_path / "seed.pcd", binary)
    cases = list(mutate_bytes(seed, 15, 200)) + list(mutate_numbers(seed, 16, 200))
    path = tmp_path / "mutant.pcd"
    outcomes = _run_cases(cases, path, read_pcd, lambda e: str(path) in str(e))
    assert sum(outcomes.values()) == 400
    assert outcomes.get("FormatError", 0) > 50 and outcomes.get("read", 0) > 20, outcomes


# -- pcap / pcapng -----------------------------------------------------------------------------


def _frames(pcap: bytes) -> list[bytes]:
    """The link-layer frames of a little-endian classic pcap."""
    frames, offset = [], 24
    while offset < len(pcap):
        incl = struct.unpack_from("<I", pcap, offset + 8)[0]
        frames.append(pcap[offset + 16 : offset + 16 + incl])
        offset += 16 + incl
    return frames


def _block(btype: int, body: bytes) -> bytes:
    body += b"\0" * (-len(body) % 4)
    return struct.pack("<II", btype, 12 + len(body)) + body + struct.pack("<I", 12 + len(body))


def _pcapng(frames: list[bytes]) -> bytes:
    """A pcapng of ``frames`` (section header, one Ethernet interface, enhanced packets)."""
    out = _block(0x0A0D0D0A, struct.pack("<IHHq", 0x1A2B3C4D, 1, 0, -1))
    out += _block(1, struct.pack("<HHI", 1, 0, 65535))
    for k, f in enumerate(frames):
        out += _block(6, struct.pack("<IIIII", 0, 0, 1000 * k, len(f), len(f)) + f)
    return out


@pytest.mark.parametrize("kind", ["pcap", "pcapng"])
def test_fuzz_pcap(tmp_path: Path, kind: str):
    payloads = [(0.1 * k, bytes(range(k, k + 40 + 13 * k))) for k in range(5)]
    write_pcap(tmp_path / "seed.pcap", payloads)
    seed = (tmp_path / "seed.pcap").read_bytes()
    if kind == "pcapng":
        seed = _pcapng(_frames(seed))
    got = [p for _, p in read_udp_payloads(_write(tmp_path / "check", seed), port=None)]
    assert got == [p for _, p in payloads]  # the seed itself reads back whole
    path = tmp_path / f"mutant.{kind}"
    cases = list(mutate_bytes(seed, 25 if kind == "pcap" else 26, 300))
    outcomes = _run_cases(cases, path, lambda p: list(read_udp_payloads(p, port=None)),
                          lambda e: str(path) in str(e))  # fmt: skip
    assert outcomes.get("read", 0) > 50, outcomes


def _write(path: Path, data: bytes) -> Path:
    path.write_bytes(data)
    return path


# -- ROS 2 bags --------------------------------------------------------------------------------


def _bag_seed(path: Path) -> Path:
    from rosbags.rosbag2 import Writer

    from octopath.data import rosbag

    from . import bags

    store = rosbag.typestore()
    rng = np.random.default_rng(2)
    with Writer(path, version=9) as w:
        c_pc = w.add_connection("/points", rosbag.POINTCLOUD2, typestore=store)
        c_od = w.add_connection("/odom", rosbag.ODOMETRY, typestore=store)
        for k in range(4):
            t = 10**9 + k * 10**8
            w.write(c_od, t, store.serialize_cdr(bags.odometry(t, 0.1 * k, 0.0, 0.0),
                                                 rosbag.ODOMETRY))  # fmt: skip
            msg = bags.pointcloud2(t, rng.normal(size=(6, 3)).astype(np.float32),
                                   np.ones(6, np.float32))  # fmt: skip
            w.write(c_pc, t, store.serialize_cdr(msg, rosbag.POINTCLOUD2))
    return path


def _read_bag(folder: Path) -> None:
    from octopath.data import rosbag

    info = rosbag.inspect_bag(folder)
    for topic, _, msg in rosbag.iter_messages(folder):
        if topic == "/points":
            try:
                rosbag.pointcloud2_fields(msg)
            except FormatError as e:  # a message, not a file: it names the message
                assert "PointCloud2" in str(e)
    odom = info.topic_of_type(rosbag.ODOMETRY)
    if odom is not None:
        rosbag.read_odometry(folder, odom)


@pytest.mark.parametrize("part", ["db3", "metadata"])
def test_fuzz_rosbag(tmp_path: Path, part: str):
    pytest.importorskip("rosbags")
    seed_dir = _bag_seed(tmp_path / "seed")
    _read_bag(seed_dir)
    db3 = next(seed_dir.glob("*.db3"))
    bag = tmp_path / "bag"
    shutil.copytree(seed_dir, bag)
    if part == "db3":
        target = bag / db3.name
        cases = list(mutate_bytes(db3.read_bytes(), 35, 100))
    else:
        target = bag / "metadata.yaml"
        text = target.read_bytes()
        cases = list(mutate_numbers(text, 36, 50)) + list(mutate_bytes(text, 37, 50))

    def read(_: Path) -> None:
        for stale in bag.glob("*-journal"):
            stale.unlink()
        _read_bag(bag)

    outcomes = _run_cases(cases, target, read, lambda e: str(bag) in str(e))
    assert sum(outcomes.values()) == len(cases) >= 100, outcomes


# -- experiment configs ------------------------------------------------------------------------


def test_fuzz_experiment_config():
    """Mutants of the shipped demo config: accepted, or refused with a ``ValueError`` whose
    message starts with the key path of the fault (``config...``)."""
    pytest.importorskip("torch")
    from octopath.evaluate.config import builtin_config, config_from_dict

    base = json.loads(builtin_config("demo").read_text())
    outcomes: dict[str, int] = {}
    for i, tree in enumerate(mutate_tree(base, 45, 300)):
        try:
            config_from_dict(tree)
            kind = "accepted"
        except ValueError as e:
            assert str(e).startswith("config"), f"case {i}: {e}"
            kind = "refused"
        except Exception as e:
            pytest.fail(f"case {i}: {type(e).__name__}: {e} for {tree}")
        outcomes[kind] = outcomes.get(kind, 0) + 1
    assert outcomes.get("refused", 0) > 150 and outcomes.get("accepted", 0) > 10, outcomes

"""The live stream on loopback: the real capture replayed as the sensor sends it, received by
:class:`octopath.live.PandarStream`, against decoding the same packets directly."""

from __future__ import annotations

import socket
import threading
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from octopath import PandarDecoder
from octopath.live import PandarStream, number_packet, recorded_packets, replay_udp


@pytest.fixture(scope="module")
def packets(pandar_dir: Path) -> list[tuple[float, bytes]]:
    return recorded_packets(pandar_dir / "bag")


@pytest.fixture(scope="module")
def calibration(pandar_dir: Path) -> Path:
    return pandar_dir / "Pandar40P.csv"


def direct(calibration: Path, payloads: list[bytes]) -> list[dict[str, Any]]:
    """The revolutions of decoding the payloads in order, no network."""
    dec = PandarDecoder(calibration)
    dec.push(payloads)
    out = []
    while (rev := dec.pop()) is not None:
        out.append(rev)
    return out


def receive(stream: PandarStream, send: Any) -> tuple[list[dict[str, Any]], Any]:
    """Runs ``send()`` in a thread while collecting the stream until its timeout."""
    result: dict[str, Any] = {}
    sender = threading.Thread(target=lambda: result.update(sent=send()))
    sender.start()
    revs = list(stream)
    sender.join()
    return revs, result.get("sent")


def assert_same(got: list[dict[str, Any]], want: list[dict[str, Any]]) -> None:
    assert [r["index"] for r in got] == [r["index"] for r in want]
    for a, b in zip(got, want):
        for key in ("xyz", "intensity", "time", "ring"):
            np.testing.assert_array_equal(a[key], b[key])
        assert a["complete"] and a["packets"] == b["packets"]


def test_replay_at_rate_1_equals_decoding_the_bag(packets, calibration):
    with PandarStream(calibration, 0, host="127.0.0.1", timeout=0.5) as stream:
        revs, sent = receive(stream, lambda: replay_udp(packets, stream.port, rate=1.0))
        stats = stream.stats
        assert stream.ended == "timeout"
    want = direct(calibration, [p for _, p in packets])
    assert len(want) == 2  # the first and last of the four messages hold partial ones
    assert_same(revs, want)
    assert sent == len(packets) == 1439
    assert stats["datagrams"] == stats["numbered"] == stats["packets_accepted"] == sent
    assert stats["lost"] == stats["out_of_order"] == stats["packets_rejected"] == 0
    assert (stats["first_sequence"], stats["last_sequence"]) == (1, sent)
    assert stats["revolutions"] == 2 and stats["revolutions_dropped"] == 0
    for r in revs:
        assert r["host_time"] <= r["host_time_completed"]
    assert np.all(np.diff([r["host_time_completed"] for r in revs]) > 0)


def test_replay_at_rate_4_keeps_up_or_counts_exactly_what_it_lost(packets, calibration):
    repeat = 3
    with PandarStream(calibration, 0, host="127.0.0.1", timeout=0.5, queue=64) as stream:
        revs, sent = receive(stream, lambda: replay_udp(packets, stream.port, rate=4.0,
                                                        repeat=repeat))  # fmt: skip
        stats = stream.stats
    assert sent == repeat * len(packets)
    first, last = stats["first_sequence"], stats["last_sequence"]
    # Between the first and the last number it saw, every datagram was received or counted lost
    # (loopback does not duplicate datagrams).
    assert stats["numbered"] + stats["lost"] == last - first + 1
    assert 1 <= first <= last <= sent and stats["datagrams"] == stats["numbered"]
    if stats["lost"] == 0 and (first, last) == (1, sent):
        assert_same(revs, direct(calibration, [p for _, p in packets] * repeat))


def test_datagrams_never_sent_are_counted_lost_and_late_ones_out_of_order(packets, calibration):
    """The sender leaves out every 50th number; then five numbers arrive as 1, 2, 4, 3, 5."""
    with PandarStream(calibration, 0, host="127.0.0.1", timeout=0.4) as stream:
        _, sent = receive(stream, lambda: replay_udp(packets, stream.port, rate=8.0,
                                                        skip=lambda s: s % 50 == 0))  # fmt: skip
        stats = stream.stats
    skipped = len(packets) // 50
    assert sent == len(packets) - skipped
    assert stats["numbered"] == sent and stats["lost"] == skipped
    assert stats["out_of_order"] == 0 and stats["azimuth_gaps"] >= skipped
    payload = packets[100][1]
    with PandarStream(calibration, 0, host="127.0.0.1", timeout=0.3) as stream:
        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            for seq in (1, 2, 4, 3, 5):
                s.sendto(number_packet(payload, seq), ("127.0.0.1", stream.port))
        list(stream)
        stats = stream.stats
    assert (stats["numbered"], stats["lost"], stats["out_of_order"]) == (5, 0, 1)


def test_malformed_datagrams_are_counted_and_skipped(packets, calibration):
    rng = np.random.default_rng(7)
    junk = [b"", b"\x00" * 10, rng.bytes(1262), rng.bytes(1266), rng.bytes(2000),
            b"\xff\xee" * 631]  # fmt: skip
    bad = {5: junk[0], 200: junk[1], 400: junk[2], 700: junk[3], 900: junk[4], 1200: junk[5]}
    stream_packets: list[tuple[float, bytes]] = []
    for i, (t, p) in enumerate(packets):
        if i in bad:
            stream_packets.append((t, bad[i]))
        stream_packets.append((t, p))
    with PandarStream(calibration, 0, host="127.0.0.1", timeout=0.4) as stream:
        revs, sent = receive(stream, lambda: replay_udp(stream_packets, stream.port,
                                                        number=False))  # fmt: skip
        stats = stream.stats
    assert sent == len(packets) + len(bad)
    assert stats["datagrams"] == sent
    assert stats["packets_rejected"] == len(bad)
    assert stats["rejected"]["length"] == 3  # 0, 10 and 2000 bytes
    assert stats["rejected"]["azimuth"] == 1  # markers right, azimuth 0xEEFF past 360°
    assert stats["packets_accepted"] == len(packets)
    assert_same(revs, direct(calibration, [p for _, p in packets]))


def test_a_socket_timeout_ends_the_stream_cleanly(calibration):
    with PandarStream(calibration, 0, host="127.0.0.1", timeout=0.2) as stream:
        assert list(stream) == [] and stream.ended == "timeout"
        assert stream.next(0.0) is None
    with PandarStream(calibration, 0, host="127.0.0.1", timeout=30.0) as stream:
        assert stream.next(0.05) is None and stream.ended is None
        stream.close()
        assert stream.ended == "stopped" and list(stream) == []


def test_bad_arguments_are_clear_errors(calibration, tmp_path):
    with pytest.raises(ValueError, match="port"):
        PandarStream(calibration, 70000)
    with pytest.raises(ValueError, match="timeout"):
        PandarStream(calibration, 0, timeout=-1.0)
    with pytest.raises(ValueError, match="host"):
        PandarStream(calibration, 0, host="not-an-address")
    with pytest.raises(OSError, match=r"nope\.csv"):
        PandarStream(tmp_path / "nope.csv", 0)
    with PandarStream(calibration, 0, host="127.0.0.1") as first:
        with pytest.raises(OSError, match="cannot receive"):
            PandarStream(calibration, first.port, host="127.0.0.1")
    with pytest.raises(ValueError, match="rate"):
        replay_udp([], 2368, rate=0.0)
    with pytest.raises(OSError, match="no such"):
        recorded_packets(tmp_path / "missing.pcap")


def test_pcap_and_bag_give_the_same_packets(packets, tmp_path):
    from octopath.data.pcap import write_pcap

    write_pcap(tmp_path / "cap.pcap", packets)
    again = recorded_packets(tmp_path / "cap.pcap")
    assert [p for _, p in again] == [p for _, p in packets]
    np.testing.assert_allclose([t for t, _ in again], [t for t, _ in packets], atol=1e-6)


def test_cli_replay_udp_feeds_the_stream(pandar_dir, calibration, capsys):
    from octopath.cli import main

    with PandarStream(calibration, 0, host="127.0.0.1", timeout=0.5) as stream:
        argv = ["replay-udp", str(pandar_dir / "bag"), "--port", str(stream.port), "--rate", "2"]
        revs, code = receive(stream, lambda: main(argv))
    assert code == 0 and len(revs) == 2
    assert "sent 1439 datagrams" in capsys.readouterr().out


def test_live_runner_plans_at_the_odometry_pose_and_logs_at_the_control_rate(
    packets, calibration, tmp_path
):
    """The capture replayed three times into a LiveRunner (follow-route, a coarse map) while
    odometry says the robot drives along x at 1 m/s: every scan is inserted at the pose the
    odometry gives for its host receive time; the CSV has one row per control tick."""
    import csv
    import time

    from octopath import LiveRunner, LocalPlanner
    from octopath.data.inputs import DatasetConfig
    from octopath.mcap_log import PLAN, POSE, SCAN, McapLog, read_log

    planner = LocalPlanner("follow-route", config=DatasetConfig(resolution=0.5, max_range=15.0,
                                                                dt=0.2))  # fmt: skip
    route = np.array([[0.0, 0.0], [60.0, 0.0]])
    plans = []
    with PandarStream(calibration, 0, host="127.0.0.1", timeout=0.5) as stream, \
            McapLog(tmp_path / "run.mcap") as log:  # fmt: skip
        runner = LiveRunner(planner, stream, route, log=log, csv_path=tmp_path / "run.csv",
                            on_plan=plans.append)  # fmt: skip
        t0 = time.time()
        for k in range(-10, 300):
            runner.odometry(t0 + 0.1 * k, 0.1 * k, 0.0, 0.0, 1.0)
        sender = threading.Thread(target=replay_udp, args=(packets, stream.port),
                                  kwargs={"repeat": 3})  # fmt: skip
        sender.start()
        summary = runner.run()
        sender.join()
    assert summary.ended == "timeout" and summary.stream["lost"] == 0
    assert summary.revolutions + summary.skipped == summary.stream["revolutions"]
    assert summary.revolutions >= 4 and summary.plans == len(plans) >= 1
    got: dict = {}
    for topic, t, msg in read_log(tmp_path / "run.mcap"):
        got.setdefault(topic, []).append((t, msg))
    assert len(got[SCAN]) == len(got[POSE]) == summary.revolutions
    assert len(got[PLAN]) == summary.plans
    for t, msg in got[POSE]:  # the pose at the scan's receive time: x = t - t0 (1 m/s)
        assert msg.pose.position.x == pytest.approx(t * 1e-9 - t0, abs=1e-6)
    with open(tmp_path / "run.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == summary.ticks >= 1
    times = np.array([float(r["t"]) for r in rows])
    assert np.all(np.diff(times) > 0)
    assert all(float(r["v"]) >= 0.0 for r in rows)


def test_cli_run_without_traffic_ends_at_its_timeout(calibration, tmp_path, capsys):
    from octopath.cli import main

    (tmp_path / "route.csv").write_text("0,0\n10,0\n")
    code = main(["run", "-", "--method", "follow-route", "--udp", "0", "--host", "127.0.0.1",
                 "--calibration", str(calibration), "--route", str(tmp_path / "route.csv"),
                 "--timeout", "0.3", "--resolution", "0.5", "--out",
                 str(tmp_path / "plans.csv")])  # fmt: skip
    out = capsys.readouterr().out
    assert code == 0 and "0 revolutions" in out and "stream timeout" in out
    assert (tmp_path / "plans.csv").read_text().startswith("t,plan_t,")

"""The live receiver at the sensor's rate: throughput, CPU share and arrival-to-revolution latency.

The real capture's packets (1,439, four revolutions, dual return) are sent over loopback by a
separate process (``octopath replay-udp``, looped) at the sensor's timing, about 3,600
packets/s, and at 8× that. Two receivers take them in turn, each in this process:

* ``PandarStream``: the Rust receive thread (no GIL), revolutions handed to Python.
* the peer, a Python receive loop: a thread reading the socket and pushing each datagram into
  :class:`octopath.PandarDecoder` (the decoding is the same Rust code), the way one would
  write it without a native receiver.

Per run: datagrams received per second, lost datagrams (from the sender's sequence numbers),
this process's CPU time over the wall time (the receiver's whole cost, Python consumer
included), and the latency from the arrival of the datagram that completes a revolution to
the moment the consumer holds its arrays, median and p99. Ratios are the peer's over
PandarStream's.
"""

from __future__ import annotations

import os
import resource
import socket
import struct
import subprocess
import sys
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

import octopath as op
from octopath.live import PandarStream

DATA = Path(__file__).resolve().parent.parent.parent / "shared" / "data" / "lidar" / "pandar40p"
SECONDS = 8.0
"""Sender time per run at 1×: 20 passes of the 0.4 s capture."""


def _cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _sender(port: int, rate: float, loops: int) -> subprocess.Popen[bytes]:
    cmd = [sys.executable, "-m", "octopath.cli", "replay-udp", str(DATA / "bag"), "--port",
           str(port), "--rate", str(rate), "--loop", str(loops)]  # fmt: skip
    return subprocess.Popen(cmd, stdout=subprocess.DEVNULL)


def run_stream(rate: float, loops: int) -> dict[str, Any]:
    """PandarStream; timed from its first revolution to its last."""
    lat = []
    with PandarStream(DATA / "Pandar40P.csv", 0, host="127.0.0.1", timeout=3.0, queue=64) as s:
        proc = _sender(s.port, rate, loops)
        first = s.next()  # the sender is up: time from here
        c0 = c1 = _cpu()
        w0 = w1 = time.perf_counter()
        n = 1 if first is not None else 0
        for rev in s:
            lat.append(time.time() - rev["host_time_completed"])
            n += 1
            c1, w1 = _cpu(), time.perf_counter()
        wall, cpu = w1 - w0, c1 - c0
        proc.wait()
        st = s.stats
    return {"datagrams": st["datagrams"], "lost": st["lost"], "wall": wall, "cpu": cpu,
            "revolutions": n, "latency": np.asarray(lat)}  # fmt: skip


def run_python_loop(rate: float, loops: int) -> dict[str, Any]:
    """The peer: a Python thread reading the socket into a PandarDecoder."""
    dec = op.PandarDecoder(DATA / "Pandar40P.csv")
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(3.0)
    port = sock.getsockname()[1]
    out: list[tuple[float, dict[str, Any]]] = []
    counts = {"datagrams": 0, "highest": 0, "numbered": 0}
    ready = threading.Condition()
    done = threading.Event()

    def loop() -> None:
        buf = bytearray(65536)
        while True:
            try:
                n = sock.recv_into(buf)
            except (socket.timeout, OSError):
                break
            arrival = time.time()
            counts["datagrams"] += 1
            if n == 1266:
                counts["numbered"] += 1
                counts["highest"] = max(counts["highest"], struct.unpack_from("<I", buf, 1262)[0])
            if dec.push([bytes(buf[:n])]):
                with ready:
                    while (rev := dec.pop()) is not None:
                        out.append((arrival, rev))
                    ready.notify()
        done.set()
        with ready:
            ready.notify()

    proc = _sender(port, rate, loops)
    thread = threading.Thread(target=loop, daemon=True)
    thread.start()
    lat = []
    started = False
    c0 = c1 = w0 = w1 = 0.0
    n = 0
    while True:
        with ready:
            while not out and not done.is_set():
                ready.wait()
            items, out[:] = list(out), []
        now = time.time()
        for arrival, _ in items:
            if not started:
                started, c0, w0 = True, _cpu(), time.perf_counter()
            else:
                lat.append(now - arrival)
            n += 1
        if items:
            c1, w1 = _cpu(), time.perf_counter()
        if done.is_set() and not out:
            break
    wall, cpu = w1 - w0, c1 - c0
    proc.wait()
    sock.close()
    lost = counts["highest"] - counts["numbered"]
    return {"datagrams": counts["datagrams"], "lost": lost, "wall": wall, "cpu": cpu,
            "revolutions": n, "latency": np.asarray(lat)}  # fmt: skip


def _row(name: str, rate: float, r: dict[str, Any]) -> list[str]:
    lat = r["latency"] * 1e3
    med = float(np.median(lat)) if len(lat) else float("nan")
    p99 = float(np.percentile(lat, 99)) if len(lat) else float("nan")
    return [name, f"{rate:g}x", f"{r['datagrams']:,}", f"{r['lost']}",
            f"{r['datagrams'] / max(r['wall'], 1e-9):,.0f}", f"{100 * r['cpu'] / r['wall']:.1f} %",
            f"{med:.2f}", f"{p99:.2f}", f"{r['revolutions']}"]  # fmt: skip


def main() -> str:
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    rows = [["receiver", "rate", "datagrams", "lost", "datagrams/s", "CPU share",
             "latency median (ms)", "latency p99 (ms)", "revolutions"]]  # fmt: skip
    ratios = []
    for rate in (1.0, 8.0):
        loops = max(int(SECONDS * rate / 0.4), 1)
        ours = run_stream(rate, loops)
        peer = run_python_loop(rate, loops)
        rows.append(_row("PandarStream (Rust thread)", rate, ours))
        rows.append(_row("Python socket loop (peer)", rate, peer))
        cpu = (peer["cpu"] / peer["wall"]) / max(ours["cpu"] / ours["wall"], 1e-9)
        lat = np.median(peer["latency"]) / max(np.median(ours["latency"]), 1e-9)
        p99 = np.percentile(peer["latency"], 99) / max(np.percentile(ours["latency"], 99), 1e-9)
        ratios.append(f"| {rate:g}x | {cpu:.2f} | {lat:.2f} | {p99:.2f} |")
    table = ["| " + " | ".join(r) + " |" for r in rows]
    table.insert(1, "|" + "---|" * len(rows[0]))
    return "\n".join([*table, "", "Peer over PandarStream (above 1: PandarStream is cheaper / "
                      "faster):", "", "| rate | CPU share | latency median | latency p99 |",
                      "|---|---|---|---|", *ratios])  # fmt: skip

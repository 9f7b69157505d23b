"""Issue 15's recount: every example of its sections 1-7 tried again, each in a child process
of its own, and counted as the issue's Target asks (0 crashes, 0 aborts, 0 hangs past 30 s, 0
silent wrong results; every error of a documented type naming its argument or file).

Run from the repository root: ``.venv/bin/python scripts/recount_issue15.py`` (about a minute
on a loaded 2-core machine; each case is cut at 30 s). It prints one Markdown row per case and
the counts, and exits 1 when any case is not "ok". Cases that need a recording, a bag or a
folder reuse the tests' own builders (``tests/``), so the script and the tests try the same
inputs.

Outcomes: ``ok`` (the documented error naming the argument or file, or the right result),
``crash`` (a ``PanicException`` or an undocumented exception type), ``unnamed`` (a documented
type whose message names nothing), ``abort`` (the process died), ``hang`` (past 30 s),
``silent`` (a wrong result returned without an error).
"""

from __future__ import annotations

import contextlib
import io
import math
import multiprocessing as mp
import re
import sys
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402

import octopath as op  # noqa: E402
from octopath.errors import FormatError  # noqa: E402

HANG_S = 30.0
DOCUMENTED = (ValueError, FormatError, OSError, MemoryError)
SCOUT = op.SkidSteer.scout2()


@dataclass
class Case:
    """One example: ``run`` raises the documented error (``names`` matches its message) or
    returns what ``check`` accepts."""

    section: int
    name: str
    run: Callable[[Path], Any]
    names: str | None = None
    check: Callable[[Any], bool] | None = None


def _free(n: int = 40) -> np.ndarray:
    return np.zeros((n, n), np.int8)


def _timed_plan(planner: Any, n: int) -> dict[str, Any]:
    grid = np.zeros((n, n), np.int8)
    t0 = time.perf_counter()
    result = planner.plan(grid, (0, 0), 0.1, (1.0, 1.0, 0.0), (500.0, 500.0, 0.0))
    seconds = time.perf_counter() - t0
    return {"found": bool(result), "reason": result.reason, "seconds": seconds}


def _budget_kept(budget: float) -> Callable[[dict[str, Any]], bool]:
    # the call returns at its budget; reading the grid in (36 M cells) comes on top
    return lambda r: not r["found"] and r["reason"] == "time_limit" and r["seconds"] < 1.0


def _cli(args: list[str]) -> tuple[int, str]:
    import octopath.cli as cli

    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main(args)
    return code, err.getvalue()


def _one_line(r: tuple[int, str]) -> bool:
    code, err = r
    return code == 2 and len(err.splitlines()) == 1 and "Traceback" not in err


def _pcd(tmp: Path) -> Path:
    from octopath.data.pcd import write_pcd

    write_pcd(tmp / "some.pcd", {"x": np.zeros(3, np.float32)})
    return tmp / "some.pcd"


def _recording(tmp: Path, version: int) -> Path:
    from octopath.testing.recordings_v1 import write_v1
    from tests.test_recording import _drive, _scans, _states

    path = tmp / f"v{version}"
    if version == 1:
        write_v1(path, _scans(12, seed=1), *_states(12))
    else:
        _drive(path, 12, seed=1)
    return path


def _frames(change: Callable[[Any], Any], version: int) -> Callable[[Path], Any]:
    def run(tmp: Path) -> Any:
        from octopath.data.recording import Recording
        from tests.test_recording_checks import _rewrite_frames

        path = _recording(tmp, version)
        _rewrite_frames(path, change)
        rec = Recording(path)
        rec.verify()
        return [len(s.points) for s in rec.scans()]

    return run


def _fortran(tmp: Path) -> Any:
    from octopath.data.recording import Recording

    path = _recording(tmp, 1)
    np.save(path / "points.npy", np.asfortranarray(np.load(path / "points.npy")))
    return Recording(path)


def _nan_route(version: int) -> Callable[[Path], Any]:
    def run(tmp: Path) -> Any:
        import json

        import polars as pl

        from octopath.data import checks
        from octopath.data.recording import Recording

        path = _recording(tmp, version)
        pl.DataFrame({"x": [0.0, math.nan], "y": [0.0, 1.0]}).write_parquet(path / "route.parquet")
        if version == 2:
            m = json.loads((path / "manifest.json").read_text())
            m["files"]["route.parquet"] = checks.file_entry(path / "route.parquet")
            (path / "manifest.json").write_text(json.dumps(m))
        return Recording(path).route()

    return run


def _garbage_frames(version: int) -> Callable[[Path], Any]:
    """64 bytes of 0xff inside frames.parquet. Format 2 checksums every file, so it must be
    refused; format 1 has no checksums, so a change that leaves a valid table may read (the
    case then returns "read"), but any error must be a FormatError."""

    def run(tmp: Path) -> Any:
        from octopath.data.recording import Recording

        path = _recording(tmp, version)
        raw = bytearray((path / "frames.parquet").read_bytes())
        raw[len(raw) // 2 : len(raw) // 2 + 64] = b"\xff" * 64
        (path / "frames.parquet").write_bytes(bytes(raw))
        try:
            rec = Recording(path)
            rec.verify()
            list(rec.scans())
        except FormatError:
            if version == 2:
                raise
            return "refused"
        return "read"

    return run


def _corrupt_db3(tmp: Path) -> Any:
    from octopath.data import rosbag
    from tests.test_hardening import _bag

    s = 10**9
    bag = _bag(
        tmp / "bag", [k * s // 10 for k in range(30)], [s // 2 + k * s // 2 for k in range(4)]
    )
    db = next(bag.glob("*.db3"))
    raw = bytearray(db.read_bytes())
    raw[4096 : 4096 + 512] = b"\x5a" * 512  # the second page
    db.write_bytes(bytes(raw))
    return list(rosbag.iter_messages(bag))


def _typo_in_section(tmp: Path) -> Any:
    from octopath.evaluate.config import check_sections, config_from_dict, load_config

    d = load_config("demo").to_dict()
    cfg = config_from_dict({**d, "hybrid_astar": {"time_budgt": 0.5}})
    check_sections(cfg)
    return cfg


def _threads(tmp: Path) -> bool:
    import threading

    rng = np.random.default_rng(4)
    tree = op.Octree(0.1, threads=1)
    errors: list[BaseException] = []
    done = threading.Event()

    def mapping() -> None:
        try:
            for _ in range(8):
                tree.insert_point_cloud(rng.uniform(-5, 5, (2000, 3)).astype(np.float32), (0, 0, 0))
        except BaseException as e:
            errors.append(e)
        finally:
            done.set()

    def planning() -> None:
        try:
            probe = rng.uniform(-5, 5, (500, 3)).astype(np.float32)
            while not done.is_set():
                tree.occupancy(probe)
                tree.dense_window((0, 0), 0.0, (16, 16), 0.25, (-1.0, 1.0))
        except BaseException as e:
            errors.append(e)

    ts = [threading.Thread(target=mapping), threading.Thread(target=planning)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return not errors


def _test(fn_name: str, module: str) -> Callable[[Path], Any]:
    """A named test of the suite, run as it is: passing is the right result."""

    def run(tmp: Path) -> bool:
        import importlib

        fn = getattr(importlib.import_module(f"tests.{module}"), fn_name)
        fn(tmp)
        return True

    return run


def _ground_truth(tmp: Path) -> Any:
    ep = op.Simulator("indoor", None, duration=5.0).episode(0)
    return ep.ground_truth_grid([0.0] * 2000, (0, 0), (8192, 8192), 0.1)


def _nearest(tmp: Path) -> Any:
    grid = _free()
    grid[15:25, 15:25] = 1
    checker = op.CollisionChecker(grid, (0, 0), 0.1, (0.3, 0.3), safety_margin=0.0)
    return checker.nearest_free_pose((2.0, 2.0, 0.0), 1e9)


def _train_negative(tmp: Path) -> Any:
    from octopath.nn.train import TrainConfig

    return TrainConfig(epochs=-1)


def _splits_nan(tmp: Path) -> Any:
    from octopath.data.dataset import DatasetConfig

    return DatasetConfig(splits=(math.nan, 0.5, 0.5))


def _rows_fraction(tmp: Path) -> Any:
    from octopath.grid import GridSpec

    return GridSpec(rows=2.5)


def _split_nope(tmp: Path) -> Any:
    from octopath.data.dataset import load_split

    return load_split(tmp, "nope")


def _ascii_pcd(tmp: Path) -> Any:
    from octopath.data.pcd import read_pcd
    from tests.test_hardening import _ascii_pcd as write

    return read_pcd(write(tmp / "bad.pcd", "U", 1, "300"))


def _no_scan_in_odometry(tmp: Path) -> Any:
    from octopath.data.importer import import_bag
    from tests.test_hardening import _bag

    s = 10**9
    bag = _bag(tmp / "bag", [k * s // 10 for k in range(10)], [5 * s + k * s for k in range(3)])
    return import_bag(bag, tmp / "rec", progress=False)


def _missing_topic(tmp: Path) -> Any:
    from octopath.data.importer import import_bag
    from tests.test_hardening import _bag

    s = 10**9
    bag = _bag(
        tmp / "bag", [k * s // 10 for k in range(30)], [s // 2 + k * s // 2 for k in range(4)]
    )
    return import_bag(bag, tmp / "rec", odom_topic="/nope", progress=False)


def _plan(planner: Any) -> Callable[[Path], Any]:
    return lambda tmp: planner().plan(_free(), (0, 0), 0.1, (1.0, 1.0, 0.0), (3.0, 3.0, 0.0))


FRAMES = {
    "offsets shifted past the end": lambda d: d.with_columns(d["offset"] + 10**6),
    "counts multiplied": lambda d: d.with_columns(d["count"] * 3),
    "counts negative": lambda d: d.with_columns(-d["count"]),
    "counts zero": lambda d: d.with_columns(d["count"] * 0),
}

CASES = [
    Case(1, "dense_window z_range ±1e30", lambda t: op.Octree(0.1).dense_window(
        (0, 0), 0.0, (4, 4), 0.25, (-1e30, 1e30)), "z_range"),
    Case(1, "dense_window z_range ±1e9", lambda t: op.Octree(0.1).dense_window(
        (0, 0), 0.0, (4, 4), 0.25, (-1e9, 1e9)), "z_range"),
    Case(1, "dense_window cell 1e4", lambda t: op.Octree(0.1).dense_window(
        (0, 0), 0.0, (1, 1), 1e4, (0, 1)), "cell|z_range"),
    Case(1, "HybridAStar output_step 1e-12", _plan(
        lambda: op.HybridAStar(SCOUT, output_step=1e-12)), "output_step"),
    Case(1, "ReedsShepp.sample step 1e-9", lambda t: op.ReedsShepp(1).sample(
        (0, 0, 0), (1e3, 0, 0), 1e-9), "step"),
    Case(1, "Dubins.sample step 1e-9", lambda t: op.Dubins(1).sample(
        (0, 0, 0), (1e3, 0, 0), 1e-9), "step"),
    Case(1, "ground_truth_grid 2000 x 8192²", _ground_truth, "times|shape|grid"),
    Case(1, "HybridAStar footprint 1e6", _plan(
        lambda: op.HybridAStar(SCOUT, footprint=(1e6, 1e6))), "footprint"),
    Case(1, "CollisionChecker footprint 1e5", lambda t: op.CollisionChecker(
        _free(), (0, 0), 0.1, (1e5, 1e5)), "footprint"),
    Case(1, "nearest_free_pose 1e9", _nearest,
         check=lambda p: p is not None and abs(math.hypot(p[0] - 2, p[1] - 2) - 0.7) < 1e-9),
    Case(2, "HybridAStar time_budget 0 on 6000²", lambda t: _timed_plan(
        op.HybridAStar(SCOUT, time_budget=0.0), 6000), check=_budget_kept(0.0)),
    Case(2, "RRTStar time_budget 0.1 on 6000²", lambda t: _timed_plan(
        op.RRTStar(1.0, time_budget=0.1, footprint=(0.3, 0.3)), 6000), check=_budget_kept(0.1)),
    *[Case(3, f"frames.parquet {k} (v{v})", _frames(f, v), "frames.parquet")
      for k, f in FRAMES.items() for v in (1, 2)],
    Case(3, "points.npy fortran_order", _fortran, "points.npy"),
    Case(3, "NaN in route.parquet (v1)", _nan_route(1), "route.parquet"),
    Case(3, "NaN in route.parquet (v2)", _nan_route(2), "route.parquet"),
    Case(3, "garbage in frames.parquet (v1, no checksums)", _garbage_frames(1),
         check=lambda r: r in ("read", "refused")),
    Case(3, "garbage in frames.parquet (v2)", _garbage_frames(2), "frames.parquet"),
    Case(3, "corrupt .db3 page", _corrupt_db3, r"\.db3|bag"),
    Case(4, "typo in the hybrid_astar section", _typo_in_section, "hybrid_astar"),
    Case(4, "rerun in the same folder after a late-stage change", _test(
        "test_evaluate_rerun_clears_what_the_stale_stages_kept", "test_hardening"),
        check=bool),
    Case(5, "octopath export some.pcd out", lambda t: _cli(
        ["export", str(_pcd(t)), str(t / "out")]), check=_one_line),
    Case(5, "octopath bench-latency ONNX --iterations 0", lambda t: _cli(
        ["bench-latency", str(t / "ONNX"), "--iterations", "0"]), check=_one_line),
    Case(6, "Octree clamp_min 0.6 above the threshold", lambda t: op.Octree(
        0.1, clamp_min=0.6, clamp_max=0.9), "occupancy_threshold|clamp"),
    Case(6, "time_parameterise of an empty path", lambda t: op.time_parameterise(
        np.zeros((0, 3)), SCOUT, [0.0, 1.0]), "poses"),
    Case(6, "TrainConfig(epochs=-1)", _train_negative, "epochs"),
    Case(6, "DatasetConfig(splits=(nan, .5, .5))", _splits_nan, "splits"),
    Case(6, "GridSpec(rows=2.5)", _rows_fraction, "rows"),
    Case(6, "load_split(ds, 'nope')", _split_nope, "split"),
    Case(6, "ASCII PCD 300 in a U 1 field", _ascii_pcd, "bad.pcd"),
    Case(6, "import of a bag whose odometry covers no scan", _no_scan_in_odometry, "bag"),
    Case(6, "ReedsShepp.distance to 1e200", lambda t: op.ReedsShepp(1).distance(
        (0, 0, 0), (1e200, 0, 0)), "q1"),
    Case(7, "Octree shared by a mapping and a planning thread", _threads, check=bool),
    Case(7, "octopath simulate killed after its first episode resumes", _test(
        "test_simulate_killed_after_first_episode_resumes", "test_hardening"), check=bool),
    Case(7, "a failed octopath import leaves no folder", _test(
        "test_failed_import_leaves_no_unfinished_folder", "test_hardening"), check=bool),
    Case(7, "import with a missing topic", _missing_topic, "/nope"),
]  # fmt: skip


def _child(case: Case, conn: Any) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        try:
            value = case.run(Path(tmp))
        except BaseException as e:
            msg = f"{type(e).__name__}: {e}".splitlines()[0][:160] if str(e) else type(e).__name__
            if type(e).__name__ in ("Failed", "AssertionError"):  # a test saw a wrong result
                outcome = "silent"
                msg = traceback.format_exc().strip().splitlines()[-1][:160]
            elif not isinstance(e, DOCUMENTED):
                outcome = "crash"
            elif case.names is None or not re.search(case.names, str(e)):
                outcome = "unnamed" if case.names is not None else "crash"
            else:
                outcome = "ok"
        else:
            if case.check is not None:
                outcome = "ok" if case.check(value) else "silent"
            else:
                outcome = "silent"  # it should have raised
            msg = f"returned {repr(value)[:120]}"
        conn.send((outcome, msg, time.perf_counter() - t0))


def main() -> int:
    ctx = mp.get_context("fork")
    counts: dict[str, int] = {}
    print("| section | case | outcome | seconds | what happened |")
    print("|---|---|---|---|---|")
    for case in CASES:
        recv, send = ctx.Pipe(duplex=False)
        p = ctx.Process(target=_child, args=(case, send))
        t0 = time.perf_counter()
        p.start()
        p.join(HANG_S)
        if p.is_alive():
            p.kill()
            p.join()
            outcome, msg, secs = "hang", f"still running after {HANG_S:.0f} s", HANG_S
        elif recv.poll():
            outcome, msg, secs = recv.recv()
        else:
            outcome, msg = "abort", f"the process died (exit code {p.exitcode})"
            secs = time.perf_counter() - t0
        counts[outcome] = counts.get(outcome, 0) + 1
        msg = msg.replace("|", "\\|")
        print(f"| {case.section} | {case.name} | {outcome} | {secs:.2f} | {msg} |", flush=True)
    print()
    print(", ".join(f"{k}: {counts.get(k, 0)}" for k in
                    ("ok", "crash", "abort", "hang", "silent", "unnamed")))  # fmt: skip
    return 0 if counts.get("ok", 0) == len(CASES) else 1


if __name__ == "__main__":
    sys.exit(main())

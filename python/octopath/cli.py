"""The ``octopath`` command line; one subcommand per step of the paper's workflow."""

from __future__ import annotations

import argparse
import inspect
import math
import sys
import time
import traceback
from dataclasses import MISSING, fields
from pathlib import Path
from typing import Any, Callable, Sequence

import octopath
from octopath.data.inputs import DatasetConfig
from octopath.evaluate.config import ExperimentConfig
from octopath.grid import GridSpec
from octopath.nn.config import ModelConfig, TrainConfig


def _demo(args: argparse.Namespace) -> int:
    from octopath import demo

    demo.run(Path(args.out), args.config)
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from octopath.evaluate.config import load_config
    from octopath.evaluate.experiment import run
    from octopath.evaluate.report import summary_table

    cfg = load_config(args.config)
    results = run(cfg, args.out, calibration=args.calibration,
                  executor=_executor(args, cfg.workers))  # fmt: skip
    print(summary_table(results))
    print(f"report: {Path(args.out) / 'report' / 'report.md'}")
    return 0


def _import(args: argparse.Namespace) -> int:
    import numpy as np

    from octopath.data.importer import import_bag

    route = None if args.route is None else np.loadtxt(args.route, delimiter=",", ndmin=2)
    report = import_bag(
        args.bag,
        args.out,
        lidar_topic=args.lidar_topic,
        odom_topic=args.odom_topic,
        imu_topic=args.imu_topic,
        calibration=args.calibration,
        sensor_mount=args.sensor_mount,
        route=route,
    )
    print(
        f"wrote {args.out}: {report.scans} scans, {report.odometry_samples} odometry and "
        f"{report.imu_samples} IMU samples; {report.dropped_outside_odometry} scans outside "
        f"the odometry's time span dropped; topics {report.topics}"
    )
    return 0


def _inspect(args: argparse.Namespace) -> int:
    from octopath.data.inspect import describe

    print(describe(args.file))
    return 0


def dataset_config(args: argparse.Namespace) -> DatasetConfig:
    """The :class:`~octopath.data.inputs.DatasetConfig` of ``octopath dataset``'s arguments."""
    grid = GridSpec(cell=args.cell, rows=args.rows, cols=args.cols, x_min=args.x_min,
                    y_min=args.y_min)  # fmt: skip
    return DatasetConfig(grid=grid, resolution=args.resolution, tau_in=args.tau_in,
                         tau_out=args.tau_out, dt=args.dt, seed=args.seed)  # fmt: skip


def _dataset(args: argparse.Namespace) -> int:
    from octopath.data.dataset import build_dataset

    manifest = build_dataset(args.recordings, args.out, dataset_config(args), workers=args.workers,
                             executor=_executor(args, args.workers))  # fmt: skip
    print(f"wrote {args.out}: samples {manifest['samples']}, "
          f"{manifest['clamped_labels']} labels clamped into the grid")  # fmt: skip
    return 0


def train_config(args: argparse.Namespace) -> TrainConfig:
    """The :class:`~octopath.nn.config.TrainConfig` of ``octopath train``'s arguments (the
    model's sizes come from the dataset)."""
    model = {"hidden": args.hidden, "layers": args.layers, "cell": args.cell}
    return TrainConfig(epochs=args.epochs, batch_size=args.batch_size, lr=args.lr,
                       patience=args.patience, seed=args.seed, threads=args.threads,
                       model=model)  # fmt: skip


def _train(args: argparse.Namespace) -> int:
    from octopath.nn.train import train

    summary = train(args.dataset, args.out, train_config(args))
    print(f"best epoch {summary['best_epoch']}: validation NLL {summary['best_val_nll']:.3f}; "
          f"wrote {args.out}/model.pt and learning_curve.png")  # fmt: skip
    return 0


def _export(args: argparse.Namespace) -> int:
    from octopath.nn.export import export

    report = export(args.model, args.out, beam_width=args.beam_width)
    for form, r in report.items():
        print(f"{form}.onnx: opset {r['opset']}, IR {r['ir_version']}, {r['bytes'] / 1e6:.1f} MB")
    return 0


def _bench_latency(args: argparse.Namespace) -> int:
    from octopath.latency import bench_latency, format_rows

    rows = bench_latency(args.model, args.scan, args.resolution, args.threads, args.iterations,
                         args.beam_width, args.max_range)  # fmt: skip
    print(format_rows(rows))
    return 0


def _simulate(args: argparse.Namespace) -> int:
    from octopath.sim import simulate

    runs = simulate(args.family, args.episodes, args.seed, args.out,
                    calibration=args.calibration, duration=args.duration,
                    azimuth_step=args.azimuth_step, pictures=args.pictures,
                    executor=_executor(args, args.workers))  # fmt: skip
    km = sum(r["distance"] for r in runs) / 1000.0
    hits = sum(r["collisions"] for r in runs)
    print(f"wrote {len(runs)} recordings to {args.out}: {sum(r['frames'] for r in runs)} frames, "
          f"{km:.2f} km, {hits} collisions ({hits / len(runs):.2f} per episode)")  # fmt: skip
    return 0


def _replay(args: argparse.Namespace) -> int:
    import numpy as np

    from octopath.sim import replay, replay_top_view

    frames = same = 0
    for recorded, derived in replay(args.recording, args.calibration):
        frames += 1
        same += int(np.array_equal(recorded.points, derived["points"]))
    print(f"{args.recording}: {frames} scans re-derived, {same} identical to the recorded ones")
    if args.picture:
        replay_top_view(args.recording, args.picture, args.calibration)
        print(f"wrote {args.picture}")
    return 0 if same == frames else 1


def _drive(args: argparse.Namespace) -> int:
    from pathlib import Path

    from octopath.evaluate.drive import drive_from_run

    picture = args.picture
    if picture is None:
        base = Path(args.out) if args.out else Path(f"drive-{args.family}-{args.seed}")
        picture = base.with_name(f"{base.name}-{args.method}.png")
    res = drive_from_run(args.run, args.family, args.seed, args.method, out=args.out,
                         picture=picture, shape=args.shape, duration=args.duration,
                         mask_occupied=args.mask_occupied,
                         calibration=args.calibration, mcap=args.mcap)  # fmt: skip
    m = res.metrics
    print(f"{args.method} on {args.family} seed {args.seed}: "
          f"{'success' if m['success'] else 'no success'}; {m['collisions']} collisions "
          f"({m['collisions_per_km']:.1f} per km), progress {m['progress']:.1f} m "
          f"({m['progress_pct']:.0f} % of the expert's), route deviation "
          f"{m['mean_route_deviation']:.2f} m (max {m['max_route_deviation']:.2f}), min "
          f"clearance {m['min_clearance']:.2f} m, RMS jerk {m['rms_jerk']:.2f} m/s^3, "
          f"planning {m['plan_ms_median']:.1f} ms median / {m['plan_ms_p95']:.1f} ms p95, "
          f"{m['deadline_misses']} of {m['planning_cycles']} cycles over 100 ms")  # fmt: skip
    if args.out:
        print(f"recording: {args.out}")
    if args.mcap:
        print(f"MCAP log: {args.mcap}")
    print(f"top view: {picture}")
    return 0


def _replay_udp(args: argparse.Namespace) -> int:
    import time

    from octopath.live import replay_udp

    t0 = time.perf_counter()
    sent = replay_udp(args.source, args.port, host=args.host, rate=args.rate, repeat=args.loop,
                      number=not args.no_number)  # fmt: skip
    took = time.perf_counter() - t0
    print(f"sent {sent} datagrams to {args.host}:{args.port} in {took:.2f} s "
          f"({sent / max(took, 1e-9):,.0f}/s)")  # fmt: skip
    return 0


def _run(args: argparse.Namespace) -> int:
    import numpy as np

    from octopath.data.inputs import DatasetConfig
    from octopath.live import PandarStream
    from octopath.planner import LocalPlanner
    from octopath.runner import HESAI_MOUNT, LiveRunner

    route = np.loadtxt(args.route, delimiter=",", ndmin=2)
    model = None if args.model == "-" else args.model
    config = None if args.resolution is None else DatasetConfig(resolution=args.resolution)
    planner = LocalPlanner(args.method, model=model, config=config, deadline=0.1,
                           cruise_speed=args.speed)  # fmt: skip
    log = None
    csv_path = None
    if args.out is not None and str(args.out).endswith(".mcap"):
        from octopath.mcap_log import McapLog

        log = McapLog(args.out, mount=args.sensor_mount or HESAI_MOUNT,
                      metadata={"command": "octopath run", "method": args.method})  # fmt: skip
        log.route(time.time(), route)
    elif args.out is not None:
        csv_path = args.out

    def show(plan: Any) -> None:
        t = plan.timings
        print(f"plan at {plan.t:.3f}: insert {t.get('insert', 0) * 1e3:.1f} ms, window "
              f"{t.get('window', 0) * 1e3:.1f} ms, inference {t.get('inference', 0) * 1e3:.1f} "
              f"ms, cycle {t.get('cycle', 0) * 1e3:.1f} ms{' (late)' if plan.late else ''}",
              flush=True)  # fmt: skip

    with PandarStream(args.calibration, args.udp, host=args.host, timeout=args.timeout) as s:
        print(f"listening on {args.host}:{s.port}", flush=True)
        runner = LiveRunner(planner, s, route, control_rate=args.control_rate,
                            mount=args.sensor_mount or HESAI_MOUNT, log=log,
                            csv_path=csv_path, on_plan=show)  # fmt: skip
        try:
            summary = runner.run(args.duration)
        except BaseException:
            if log is not None:
                log.abort()
            raise
    if log is not None:
        log.close()
    cyc = np.asarray(summary.cycles) * 1e3
    st = summary.stream
    print(
        f"{summary.revolutions} revolutions ({summary.skipped} skipped), {summary.plans} "
        f"plans, cycle {np.median(cyc) if len(cyc) else math.nan:.1f} ms median / "
        f"{cyc.max() if len(cyc) else math.nan:.1f} ms max, {summary.misses} over the "
        f"deadline; {summary.ticks} commands; {st['datagrams']} datagrams, "
        f"{st['packets_rejected']} malformed, {st['lost']} lost; stream {summary.ended}"
    )
    if args.out:
        print(f"wrote {args.out}")
    return 0


def _export_mcap(args: argparse.Namespace) -> int:
    from octopath.mcap_log import export_recording

    counts = export_recording(args.recording, args.out, map_every=0.0 if args.no_map else
                              args.map_every, resolution=args.resolution)  # fmt: skip
    print(f"wrote {args.out}: " + ", ".join(f"{k} {v}" for k, v in counts.items() if v))
    return 0


def _convert(args: argparse.Namespace) -> int:
    from octopath.data.convert import convert

    r = convert(args.recording, args.out, calibration=args.calibration)
    print(
        f"wrote {args.out}: {r['frames']} frames ({r['image']} range images, {r['points']} "
        f"point clouds), {r['bytes_in'] / 1e6:.1f} MB -> {r['bytes_out'] / 1e6:.1f} MB"
    )
    return 0


def _executor_options(p: argparse.ArgumentParser, workers: bool = False) -> None:
    """``--executor`` and ``--address`` (and ``--workers``) for the parallel commands."""
    p.add_argument("--executor", choices=("local", "ray"), default="local",
                   help="where episodes and shards run: a local process pool (default) or a "
                        "Ray cluster (pip install 'octopath[cluster]')")  # fmt: skip
    p.add_argument("--address", help="the Ray cluster to join (default: start a local one)")
    if workers:
        p.add_argument("--workers", type=int, default=None,
                       help="local processes (default: one per CPU), or a local Ray "
                            "cluster's CPUs")  # fmt: skip


def _executor(args: argparse.Namespace, workers: int | None) -> Any:
    from octopath.executor import make_executor

    return make_executor(args.executor, args.address, workers)


def default(owner: type | Callable[..., Any], name: str) -> Any:
    """The default of field ``name`` of the dataclass ``owner`` (or of its parameter, for a
    function): the command line's defaults are those of what it feeds, never repeated here."""
    if not isinstance(owner, type):
        return inspect.signature(owner).parameters[name].default
    f = next(f for f in fields(owner) if f.name == name)
    return f.default_factory() if f.default is MISSING else f.default  # type: ignore[misc]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``octopath``."""
    from octopath.latency import bench_latency
    from octopath.sim import simulate

    parser = argparse.ArgumentParser(
        prog="octopath",
        description="OctoPath: learned local trajectory planning for mobile robots.",
    )
    parser.add_argument("--version", action="version", version=f"octopath {octopath.__version__}")
    parser.add_argument(
        "--debug", action="store_true", help="print the full traceback when a command fails"
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = sub.add_parser(
        "demo", help="the paper's workflow at small scale on the simulator, with its report"
    )
    demo.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    demo.add_argument(
        "--config", default="demo", help="experiment config JSON (default: the built-in demo)"
    )
    demo.set_defaults(func=_demo)

    ev = sub.add_parser(
        "evaluate",
        help="run an experiment (simulate, dataset, train, export, evaluate, ablation, report)",
    )
    ev.add_argument("config", help="experiment config JSON, or `demo` / `full` (built in)")
    ev.add_argument("out", help="run folder (resumes what is already there)")
    ev.add_argument("--calibration", help="Pandar40P calibration CSV (default: ../shared/...)")
    _executor_options(ev)
    ev.set_defaults(func=_evaluate)

    imp = sub.add_parser("import", help="convert a ROS 2 bag (LiDAR + odometry) to a recording")
    imp.add_argument("bag", help="bag folder (or its .db3 / .mcap file)")
    imp.add_argument("out", help="recording folder to create")
    imp.add_argument("--lidar-topic", help="PointCloud2 or PandarScan topic (default: found)")
    imp.add_argument("--odom-topic", help="nav_msgs/Odometry topic (default: found)")
    imp.add_argument("--imu-topic", help="sensor_msgs/Imu topic (default: found, optional)")
    imp.add_argument("--calibration", help="the LiDAR's calibration CSV (raw Pandar packets)")
    imp.add_argument(
        "--sensor-mount",
        type=float,
        nargs=6,
        metavar=("X", "Y", "Z", "R", "P", "YAW"),
        help="sensor pose on the robot (default: identity; Hesai frame for packets)",
    )
    imp.add_argument("--route", help="reference route CSV of x,y rows (default: driven path)")
    imp.set_defaults(func=_import)

    ds = sub.add_parser("dataset", help="self-supervised samples from recordings")
    ds.add_argument("recordings", nargs="+", help="recording folders")
    ds.add_argument("out", help="dataset folder")
    data = DatasetConfig
    ds.add_argument("--resolution", type=float, default=default(data, "resolution"),
                    help="octree resolution (m)")  # fmt: skip
    ds.add_argument("--cell", type=float, default=default(GridSpec, "cell"),
                    help="local grid cell (m)")  # fmt: skip
    ds.add_argument("--rows", type=int, default=default(GridSpec, "rows"))
    ds.add_argument("--cols", type=int, default=default(GridSpec, "cols"))
    ds.add_argument("--x-min", type=float, default=default(GridSpec, "x_min"),
                    help="rear edge of the grid (m)")  # fmt: skip
    ds.add_argument("--y-min", type=float, default=default(GridSpec, "y_min"),
                    help="right edge of the grid (m)")  # fmt: skip
    ds.add_argument("--tau-in", type=int, default=default(data, "tau_in"))
    ds.add_argument("--tau-out", type=int, default=default(data, "tau_out"))
    ds.add_argument("--dt", type=float, default=default(data, "dt"),
                    help="time between points (s)")  # fmt: skip
    ds.add_argument("--seed", type=int, default=default(data, "seed"), help="seed of the split")
    _executor_options(ds, workers=True)
    ds.set_defaults(func=_dataset)

    tr = sub.add_parser("train", help="train OctoPath on a dataset (resumes from a checkpoint)")
    tr.add_argument("dataset")
    tr.add_argument("out")
    for name, kind in (("epochs", int), ("batch_size", int), ("lr", float), ("patience", int)):
        tr.add_argument(
            f"--{name.replace('_', '-')}", type=kind, default=default(TrainConfig, name)
        )
    tr.add_argument("--hidden", type=int, default=default(ModelConfig, "hidden"))
    tr.add_argument("--layers", type=int, default=default(ModelConfig, "layers"))
    tr.add_argument("--cell", choices=("lstm", "gru"), default=default(ModelConfig, "cell"))
    tr.add_argument("--seed", type=int, default=default(TrainConfig, "seed"))
    tr.add_argument("--threads", type=int, default=default(TrainConfig, "threads"))
    tr.set_defaults(func=_train)

    ex = sub.add_parser("export", help="export a trained model to ONNX (all forms)")
    ex.add_argument("model", help="model.pt written by octopath train")
    ex.add_argument("out", help="folder for the .onnx files")
    ex.add_argument("--beam-width", type=int, default=default(ExperimentConfig, "beam_width"))
    ex.set_defaults(func=_export)

    bl = sub.add_parser("bench-latency", help="time the planning cycle with an exported model")
    bl.add_argument("model", help="export folder or .onnx file")
    bl.add_argument("--scan", help="a PCD scan to insert (default: a synthetic 72k-point scan)")
    bl.add_argument("--resolution", type=float, default=None, help="octree resolution (m)")
    bl.add_argument("--threads", type=int, default=default(bench_latency, "threads"))
    bl.add_argument("--iterations", type=int, default=default(bench_latency, "iterations"))
    bl.add_argument("--beam-width", type=int, default=default(bench_latency, "beam_width"))
    bl.add_argument(
        "--max-range", type=float, default=None,
        help="cut rays at this range (m; default: the model's dataset setting)",
    )  # fmt: skip
    bl.set_defaults(func=_bench_latency)

    si = sub.add_parser("simulate", help="record expert drives in simulated scenes")
    si.add_argument("out", help="folder for the recordings (OUT/<family>-<seed>-<k>)")
    si.add_argument("--family", choices=("indoor", "streets", "outdoor"), default="indoor")
    si.add_argument("--episodes", type=int, default=1)
    si.add_argument("--seed", type=int, default=0, help="seed of the run (episode k derives)")
    si.add_argument("--duration", type=float, default=default(simulate, "duration"),
                    help="episode length (s)")  # fmt: skip
    si.add_argument("--azimuth-step", type=float, default=default(simulate, "azimuth_step"),
                    help="LiDAR azimuth step (deg)")  # fmt: skip
    si.add_argument("--pictures", action="store_true", help="a top-view PNG per episode")
    si.add_argument(
        "--calibration",
        help="Pandar40P calibration CSV (default: ../shared/data/lidar/pandar40p/Pandar40P.csv "
        "relative to the repository, if it exists; it is not shipped in the package)",
    )
    _executor_options(si, workers=True)
    si.set_defaults(func=_simulate)

    rp = sub.add_parser("replay", help="re-derive a simulated recording's scans (and top view)")
    rp.add_argument("recording")
    rp.add_argument("--picture", help="write the top view to this PNG")
    rp.add_argument("--calibration", help="Pandar40P CSV (default: the recorded path)")
    rp.set_defaults(func=_replay)

    dr = sub.add_parser(
        "drive", help="one closed-loop drive in the simulator with a run's models and a method"
    )
    dr.add_argument("run", help="an `octopath evaluate` run folder (its models and settings)")
    dr.add_argument("--family", choices=("indoor", "streets", "outdoor"), required=True)
    dr.add_argument("--seed", type=int, required=True, help="episode seed")
    dr.add_argument("--method", required=True,
                    help="octopath, octopath-greedy, hybrid-astar, regression, neural-rrt, "
                    "follow-route, constant-motion, dwa or mppi")  # fmt: skip
    dr.add_argument("--mask-occupied", action="store_true",
                    help="octopath: mask occupied cells out of the beam search")  # fmt: skip
    dr.add_argument("--out", help="write the drive as a recording here")
    dr.add_argument("--picture", help="top-view PNG (default: beside --out, or ./drive-*.png)")
    dr.add_argument("--shape", help="route shape (default: the family's random choice)")
    dr.add_argument("--duration", type=float, help="seconds (default: the run's)")
    dr.add_argument("--calibration", help="Pandar40P calibration CSV (default: ../shared/...)")
    dr.add_argument("--mcap", help="write the drive as an MCAP log (Foxglove) here")
    dr.set_defaults(func=_drive)

    ru = sub.add_parser(
        "replay-udp", help="send a bag's or capture's Pandar packets over UDP as the sensor would"
    )
    ru.add_argument("source", help="ROS 2 bag (PandarScan) or pcap / pcapng capture")
    ru.add_argument("--port", type=int, required=True, help="destination UDP port")
    ru.add_argument("--host", default="127.0.0.1", help="destination address (default: loopback)")
    ru.add_argument("--rate", type=float, default=1.0, help="speed-up of the recorded timing")
    ru.add_argument("--loop", type=int, default=1, help="send the recording this many times")
    ru.add_argument("--no-number", action="store_true",
                    help="send the packets as recorded, without UDP sequence numbers")  # fmt: skip
    ru.set_defaults(func=_replay_udp)

    rn = sub.add_parser("run", help="plan live from the Pandar UDP stream (prints cycle times)")
    rn.add_argument("model", help="OctoPath export folder or model file, or - for methods "
                    "without one")  # fmt: skip
    rn.add_argument("--udp", type=int, default=2368, help="UDP port to listen on (default 2368)")
    rn.add_argument("--host", default="0.0.0.0", help="address to bind (default: all)")
    rn.add_argument("--calibration", required=True, help="the sensor's calibration CSV")
    rn.add_argument("--route", required=True, help="reference route CSV of x,y rows (world)")
    rn.add_argument("--method", default="octopath", help="planning method (default octopath)")
    rn.add_argument("--out", help="control-rate log: a .csv file, or a .mcap log (Foxglove)")
    rn.add_argument("--duration", type=float, help="stop after this many seconds")
    rn.add_argument("--timeout", type=float, default=2.0,
                    help="end when no packet came for this many seconds (default 2)")  # fmt: skip
    rn.add_argument("--control-rate", type=float, default=20.0, help="commands per second")
    rn.add_argument("--speed", type=float, help="cruise speed of path planners (m/s)")
    rn.add_argument("--resolution", type=float,
                    help="octree resolution (m; default: the model's)")  # fmt: skip
    rn.add_argument(
        "--sensor-mount", type=float, nargs=6, metavar=("X", "Y", "Z", "R", "P", "YAW"),
        help="the sensor's Hesai frame on the robot (default: 0 0 0 0 0 -pi/2)",
    )  # fmt: skip
    rn.set_defaults(func=_run)

    em = sub.add_parser("export-mcap", help="write a recording as an MCAP log (Foxglove)")
    em.add_argument("recording")
    em.add_argument("out", help="the .mcap file to write")
    em.add_argument("--map-every", type=float, default=0.5,
                    help="seconds between occupied-cell clouds (default 0.5)")  # fmt: skip
    em.add_argument("--no-map", action="store_true", help="no octree, no occupied cells")
    em.add_argument("--resolution", type=float, default=0.1, help="octree resolution (m)")
    em.set_defaults(func=_export_mcap)

    cv = sub.add_parser("convert", help="rewrite a recording in the current (compact) format")
    cv.add_argument("recording")
    cv.add_argument("out")
    cv.add_argument(
        "--calibration",
        help="Pandar40P CSV, to store a real drive's decoded "
        "scans as range images (default: the recording's own or the simulator's)",
    )
    cv.set_defaults(func=_convert)

    insp = sub.add_parser(
        "inspect", help="show what a bag, capture, PCD, octree or recording holds"
    )
    insp.add_argument("file")
    insp.set_defaults(func=_inspect)
    return parser


def error_line(error: BaseException) -> str:
    """An error as one line: the message of the documented kinds (``ValueError``,
    ``FormatError``, ``OSError``, ``KeyError``, ``MemoryError``), else its type and message."""
    if isinstance(error, KeyError) and len(error.args) == 1:
        message = str(error.args[0])
    else:
        message = str(error)
    if not isinstance(error, (ValueError, OSError, KeyError, MemoryError)) or not message:
        message = f"{type(error).__name__}: {message}" if message else type(error).__name__
    return "; ".join(part.strip() for part in message.splitlines() if part.strip())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``octopath`` command. Every error ends the command with one line on
    stderr and exit code 2 (``--debug`` adds the traceback); an interrupt exits with 130."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print(f"octopath {args.command}: interrupted", file=sys.stderr)
        return 130
    except SystemExit:
        raise
    except BaseException as e:  # PyO3's PanicException derives from BaseException
        if args.debug:
            traceback.print_exc()
        print(f"octopath {args.command}: {error_line(e)}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())

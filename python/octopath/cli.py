"""The ``octopath`` command line; one subcommand per step of the paper's workflow."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

import octopath


def _demo(args: argparse.Namespace) -> int:
    from octopath import demo

    demo.run(Path(args.out))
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


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``octopath``."""
    parser = argparse.ArgumentParser(
        prog="octopath",
        description="OctoPath: learned local trajectory planning for mobile robots.",
    )
    parser.add_argument("--version", action="version", version=f"octopath {octopath.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    demo = sub.add_parser("demo", help="run the built-in demo and write its report")
    demo.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    demo.set_defaults(func=_demo)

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

    insp = sub.add_parser(
        "inspect", help="show what a bag, capture, PCD, octree or recording holds"
    )
    insp.add_argument("file")
    insp.set_defaults(func=_inspect)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``octopath`` command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except (OSError, ValueError, KeyError) as e:
        print(f"octopath {args.command}: {e}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())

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
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``octopath`` command."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if not hasattr(args, "func"):
        parser.print_help()
        return 2
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())

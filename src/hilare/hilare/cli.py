"""The ``hilare`` command: one entry point for the suite's tools."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Optional


def _demo_framework(args: argparse.Namespace) -> int:
    from hilare.counter import demo
    from hilare.testing import isolate_ros_environment

    if not args.connect:
        isolate_ros_environment()
    failures = demo.run(connect=args.connect)
    return 1 if failures else 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``hilare``."""
    parser = argparse.ArgumentParser(
        prog="hilare",
        description="Hilare2 GenoM-on-ROS 2 suite: demonstrations and tools.",
    )
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    demo = commands.add_parser(
        "demo-framework",
        help="walk through every framework feature on the counter module",
        description="Start the counter module in process (or use a running one with "
        "--connect) and exercise control and execution requests, interruption, concurrent "
        "activities, bad requests, poster tracking, staleness, ZOMBIE and abort.",
    )
    demo.add_argument(
        "--connect",
        action="store_true",
        help="talk to a counter started elsewhere (ros2 run hilare counter) in the "
        "current ROS_DOMAIN_ID instead of starting one",
    )
    demo.set_defaults(run=_demo_framework)
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Entry point of ``hilare``."""
    args = build_parser().parse_args(argv)
    return int(args.run(args))


if __name__ == "__main__":
    sys.exit(main())

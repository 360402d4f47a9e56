"""Running module nodes: the executor the framework uses and a thin ``main``.

The executor is the ``SingleThreadedExecutor``, chosen by measurement (BENCHMARKS.md,
``scripts/bench_executors.py``): codels never block, so one thread suffices, and on the
rclpy 7.1.6 wheels the ``MultiThreadedExecutor`` loses most of a message stream
(rclpy issue #1452) while ``EventsExecutor.spin()`` was seen firing no timers.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable, Sequence
from typing import Optional

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node

from hilare.genom.module import ConfigError


def make_executor(context: Optional[Context] = None) -> Executor:
    """The executor every module and tool of the suite spins on."""
    if os.environ.get("HILARE_EXECUTOR", "single") == "events":
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def run_node(factory: Callable[[], Node], args: Optional[Sequence[str]] = None) -> int:
    """``rclpy.init``, build the node, spin until Ctrl-C or shutdown, clean up.

    Returns the process exit code: 2 when the node's configuration is invalid.
    """
    rclpy.init(args=list(args) if args is not None else sys.argv)
    node: Optional[Node] = None
    executor = make_executor()
    try:
        node = factory()
        executor.add_node(node)
        executor.spin()
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0

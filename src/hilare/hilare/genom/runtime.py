"""Running module nodes: the executor the framework uses and a thin ``main``.

The executor is the ``SingleThreadedExecutor``, chosen by measurement (BENCHMARKS.md,
``scripts/bench_executors.py``, ``scripts/bench_framework.py``): codels never block, so one
thread suffices. On the rclpy 7.1.6 wheels the ``MultiThreadedExecutor`` fires a 1 kHz timer
anywhere from 4.5 to 821 times a second from one run to the next (rclpy issue #1452); the
``EventsExecutor`` is cheaper per message, but its ``spin()`` fires no timers and cannot be
stopped, and it re-runs a pending coroutine without pause, so a module serving activities
uses 55-75 % of a core instead of 10 %.
``HILARE_EXECUTOR=events`` selects it anyway (driven by ``spin_once``), for measurements.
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
from hilare.genom.transport import TransportProfileError, use_fastdds_profile

SPIN_STEP = 0.1
"""[s] spin_once timeout of :func:`run_node` (``EventsExecutor.spin()`` is unusable)."""


def make_executor(context: Optional[Context] = None) -> Executor:
    """The executor every module and tool of the suite spins on."""
    if os.environ.get("HILARE_EXECUTOR", "single") == "events":
        return EventsExecutor(context=context)
    return SingleThreadedExecutor(context=context)


def run_node(factory: Callable[[], Node], args: Optional[Sequence[str]] = None) -> int:
    """``rclpy.init``, build the node, spin until Ctrl-C or shutdown, clean up.

    Returns the process exit code: 2 when the node's configuration or the Fast DDS profile
    is invalid. The suite's transport profile (:mod:`hilare.genom.transport`) is loaded first.
    """
    try:
        use_fastdds_profile()
    except TransportProfileError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    rclpy.init(args=list(args) if args is not None else sys.argv)
    node: Optional[Node] = None
    executor = make_executor()
    try:
        node = factory()
        executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=SPIN_STEP)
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

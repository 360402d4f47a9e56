"""Helpers for in-process ROS tests: a private context, an executor, waits with timeouts.

Each :class:`RosHarness` owns its own :class:`rclpy.context.Context`, so tests never share
ROS state; isolation from other processes comes from :func:`isolate_ros_environment`
(a per-run ``ROS_DOMAIN_ID`` and localhost-only discovery), called before any context starts.
"""

from __future__ import annotations

import os
import random
from collections.abc import Callable, Sequence
from typing import Any, Optional, TypeVar

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.task import Future

from hilare.genom.client import spin_until
from hilare.genom.runtime import make_executor

NodeT = TypeVar("NodeT", bound=Node)
DEFAULT_TIMEOUT = 10.0


def isolate_ros_environment(seed: Optional[int] = None) -> int:
    """Pick a ROS_DOMAIN_ID for this process (unless one is set by the caller through
    HILARE_TEST_DOMAIN_ID) and restrict discovery to this machine. Returns the domain id."""
    chosen = os.environ.get("HILARE_TEST_DOMAIN_ID")
    if chosen is None:
        rng = random.Random(seed if seed is not None else os.getpid())
        chosen = str(rng.randint(1, 101))  # 0..101 are valid on Linux for any participant count
    os.environ["ROS_DOMAIN_ID"] = chosen
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    return int(chosen)


def fresh_domain_id() -> int:
    """A ROS_DOMAIN_ID other than this process's: for a run whose nodes must not discover
    anything this process made before (DDS remembers departed participants for a while)."""
    current = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    return random.Random().choice([d for d in range(1, 102) if d != current])


class RosHarness:
    """A private ROS context with one executor; nodes added to it are destroyed on close."""

    def __init__(
        self, args: Optional[Sequence[str]] = None, domain_id: Optional[int] = None,
        executor_factory: Callable[[Context], Executor] = make_executor,
    ) -> None:
        self.context = Context()
        rclpy.init(args=list(args) if args is not None else None, context=self.context,
                   domain_id=domain_id)
        self.executor = executor_factory(self.context)
        self.nodes: list[Node] = []

    def add(self, node: NodeT) -> NodeT:
        """Spin ``node`` on the harness executor."""
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def node(self, name: str, **kwargs: Any) -> Node:
        """A plain node in the harness context (for clients and probes)."""
        return self.add(Node(name, context=self.context, **kwargs))

    def remove(self, node: Node) -> None:
        """Stop spinning and destroy ``node``."""
        self.executor.remove_node(node)
        if node in self.nodes:
            self.nodes.remove(node)
        node.destroy_node()

    def wait(
        self,
        condition: Future | Callable[[], bool],
        timeout: float = DEFAULT_TIMEOUT,
        what: str = "condition",
    ) -> None:
        """Spin until the future completes or the predicate holds; AssertionError on timeout."""
        if not spin_until(self.executor, condition, timeout):
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")

    def result(self, future: Future, timeout: float = DEFAULT_TIMEOUT, what: str = "reply") -> Any:
        """Wait for ``future`` and return its result."""
        self.wait(future, timeout, what)
        return future.result()

    def close(self) -> None:
        """Destroy the nodes, the executor and the context."""
        for node in reversed(self.nodes):
            self.executor.remove_node(node)
            node.destroy_node()
        self.nodes.clear()
        self.executor.shutdown()
        self.context.try_shutdown()

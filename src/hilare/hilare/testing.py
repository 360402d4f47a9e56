"""Helpers for in-process ROS tests: a private context, an executor, waits with timeouts.

Each :class:`RosHarness` owns its own :class:`rclpy.context.Context`, so tests never share
ROS state; isolation from other processes comes from :func:`isolate_ros_environment`
(a per-run ``ROS_DOMAIN_ID`` and localhost-only discovery), called before any context starts.
"""

from __future__ import annotations

import fcntl
import os
import random
import tempfile
from collections.abc import Callable, Sequence
from typing import IO, Any, Optional, TypeVar

import rclpy
from rclpy.context import Context
from rclpy.executors import Executor
from rclpy.node import Node
from rclpy.task import Future

from hilare.genom.client import spin_until
from hilare.genom.runtime import make_executor

NodeT = TypeVar("NodeT", bound=Node)
DEFAULT_TIMEOUT = 10.0


_DOMAIN_LOCKS: list[IO[str]] = []
"""Lock files of the domain ids this process reserved, held open until it exits."""


def reserve_domain_id(exclude: Sequence[int] = (), rng: Optional[random.Random] = None) -> int:
    """A ROS_DOMAIN_ID no other process on this machine has reserved, reserved for this one.

    Two test runs at once (two terminals, parallel helpers) that drew the same random id
    discovered each other's nodes: a goal of one interrupted the other's. Each candidate id
    has a lock file in the temporary directory; the first one this process can lock is kept
    (the lock is released when the process exits). Child processes started with the id share
    it through their parent's lock.
    """
    rng = rng or random.Random(os.getpid())
    candidates = [d for d in range(1, 102) if d not in exclude]  # 1..101: valid on Linux
    rng.shuffle(candidates)
    for domain in candidates:
        path = os.path.join(tempfile.gettempdir(), f"hilare-ros-domain-{domain}.lock")
        handle = open(path, "a")  # noqa: SIM115 - held open on purpose
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        _DOMAIN_LOCKS.append(handle)
        return domain
    return candidates[0]  # every id taken: share one rather than fail


def isolate_ros_environment(seed: Optional[int] = None) -> int:
    """Pick a ROS_DOMAIN_ID for this process (unless one is set by the caller through
    HILARE_TEST_DOMAIN_ID) and restrict discovery to this machine. Returns the domain id."""
    chosen = os.environ.get("HILARE_TEST_DOMAIN_ID")
    if chosen is None:
        chosen = str(reserve_domain_id(
            rng=random.Random(seed if seed is not None else os.getpid())))
    os.environ["ROS_DOMAIN_ID"] = chosen
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    return int(chosen)


def fresh_domain_id() -> int:
    """A ROS_DOMAIN_ID other than this process's: for a run whose nodes must not discover
    anything this process made before (DDS remembers departed participants for a while)."""
    current = int(os.environ.get("ROS_DOMAIN_ID", "0"))
    return reserve_domain_id(exclude=(current,), rng=random.Random())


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

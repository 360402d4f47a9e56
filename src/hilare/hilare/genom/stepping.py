"""Stepped execution in one process: run the graph to quiescence after each simulated instant.

Used by the in-process simulator (``hilare_sim.inprocess``) and by the stepped replay
(``hilare.recording.stepped``), which both own simulated time and advance it themselves.

Within one process Fast DDS puts a message into every matching reader's queue before
``publish`` returns (intra-process delivery), and a freshly built wait set sees it: after an
instant's messages are published, running ready callbacks until a pass over the wait set
offers nothing new leaves nothing in flight. No wall-clock wait is needed, so a step costs the
same on a quiet or a loaded machine and the same script gives the same run.
:func:`check_synchronous_delivery` verifies this premise when a run starts.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from typing import Any

from rclpy.event_handler import EventHandler
from rclpy.exceptions import InvalidHandle
from rclpy.executors import (
    Executor,
    SingleThreadedExecutor,
    TimeoutException,
    await_or_execute,
)
from rclpy.node import Node
from rclpy.subscription import Subscription
from rclpy.task import Task
from rosgraph_msgs.msg import Clock as ClockMsg

MAX_TAKEN_PER_CALLBACK = 64
"""Messages one subscription handler takes at most (a sonar cycle is 32)."""
MAX_HANDLERS_PER_SPIN = 12_800
"""Handlers one :meth:`QuiescentSpinner.spin` runs at most before it gives up on quiescence (a
livelock guard: a step of the full suite runs a few dozen)."""
DELIVERY_CHECK_TOPIC = "/_hilare/delivery_check"
MATCH_TIMEOUT = 2.0
"""[s] of wall time :class:`LocalMatching` waits for a publisher to match a local reader."""


class SteppingExecutor(SingleThreadedExecutor):
    """rclpy's single-threaded executor, with three changes for stepped runs.

    - A ready subscription's handler takes every message queued for it, not one. rclpy
      builds a whole wait set (every subscription, timer, service and action of every node)
      per message taken: the 32 ``Range`` messages of a sonar cycle cost 32 of them per
      reader. Messages of one subscription are still processed in order.
    - QoS event handlers (two per publisher and subscription: 56 of the 64 waitables of a
      Loco + US + Laser run) are left out of the wait sets. Between the suite's own
      endpoints they would only log a QoS mismatch, and they cost a third of every wait set.
    - Nodes are visited in the order they were added. rclpy keeps them in a set, whose order
      follows the nodes' addresses: which of two nodes' callbacks ready in the same pass ran
      first, and so what a timer saw, changed from one run to the next.
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._node_order: list[Node] = []

    def add_node(self, node: Node) -> bool:
        added = super().add_node(node)
        if added:
            self._node_order.append(node)
        return added

    def remove_node(self, node: Node) -> None:
        super().remove_node(node)
        if node in self._node_order:
            self._node_order.remove(node)

    def get_nodes(self) -> list[Node]:
        with self._nodes_lock:
            return [node for node in self._node_order if node in self._nodes]

    def can_execute(self, entity: Any) -> bool:
        # called for every entity of every node at every pass: kept to one expression
        return (entity.__class__ is not EventHandler and not entity._executor_event
                and entity.callback_group.can_execute(entity))

    def _take_subscription(self, sub: Subscription) -> Any:
        taken: list[tuple[Any, ...]] = []
        try:
            with sub.handle:
                while len(taken) < MAX_TAKEN_PER_CALLBACK:
                    info = sub.handle.take_message(sub.msg_type, sub.raw)
                    if info is None:
                        break
                    taken.append(info[:1] if sub._callback_type is
                                 Subscription.CallbackType.MessageOnly else info)
        except InvalidHandle:  # destroyed meanwhile, as rclpy's own take tolerates
            return None
        if not taken:
            return None

        async def _execute() -> None:
            for args in taken:
                await await_or_execute(sub.callback, *args)
        return _execute


class QuiescentSpinner:
    """Runs an executor's ready callbacks, and those they make ready, until the graph is quiet.

    rclpy's ``wait_for_ready_callbacks`` with a zero timeout makes one pass over a new wait
    set, yielding first every pending coroutine (an action's execute callback awaiting a
    future), then raises ``TimeoutException``. The graph is quiet after a pass that ran no new
    handler and in which no resumed coroutine finished: a coroutine whose future a handler
    completed is resumed in the pass after that handler's, and either finishes, or publishes
    (new handlers in the next pass), or awaits again with nothing to act on.
    """

    def __init__(self, executor: Executor) -> None:
        self.executor = executor
        self._tasks_run: weakref.WeakSet[Task] = weakref.WeakSet()
        self.unsettled = 0
        """Spins that hit :data:`MAX_HANDLERS_PER_SPIN` before the graph went quiet."""

    def spin(self) -> int:
        """Run to quiescence; returns how many handlers ran."""
        ran = 0
        fresh = False
        while ran < MAX_HANDLERS_PER_SPIN:
            try:
                handler, _, _ = self.executor.wait_for_ready_callbacks(timeout_sec=0.0)
            except TimeoutException:  # the end of one pass
                if not fresh:
                    return ran
                fresh = False
                continue
            resumed = handler in self._tasks_run
            if not resumed:
                self._tasks_run.add(handler)
            handler()
            ran += 1
            # a resumed coroutine that still waits has had nothing new to act on
            fresh = fresh or not resumed or handler.done()
            exception = handler.exception()
            if exception is not None:
                raise exception
        self.unsettled += 1
        return ran


class LocalMatching:
    """Waits, in wall time, until each publisher of ``nodes()`` has matched every
    subscription to its topic among them, whenever an endpoint appeared since the last look.

    An endpoint created during a run (a poster reader made by a request's start codel) is
    matched by DDS discovery, in wall time: a message published before that completes
    reaches the reader a step or more later, by how much depending on the machine's load,
    and a stepped run is no longer repeatable. A pair that never matches (incompatible QoS)
    is given up after ``timeout`` with a warning, and not waited for again.
    """

    def __init__(self, nodes: Callable[[], list[Node]],
                 wait: Callable[[Callable[[], bool], float, str], None],
                 timeout: float = MATCH_TIMEOUT) -> None:
        self.nodes = nodes
        self.wait = wait
        self.timeout = timeout
        self._signature = -1
        self._given_up: set[tuple[int, int]] = set()
        self.unmatched: list[str] = []
        """Publishers (``node: topic``) that did not match a local reader in time."""

    def settle(self) -> None:
        """Wait for the matches an endpoint created since the last call needs."""
        nodes = self.nodes()
        publishers = [(node, pub) for node in nodes for pub in node.publishers]
        subscriptions = [sub for node in nodes for sub in node.subscriptions]
        signature = len(publishers) * 100_003 + len(subscriptions)
        if signature == self._signature:
            return
        self._signature = signature
        readers: dict[str, int] = {}
        for sub in subscriptions:
            readers[sub.topic_name] = readers.get(sub.topic_name, 0) + 1
        for node, pub in publishers:
            expected = readers.get(pub.topic_name, 0)
            if pub.get_subscription_count() >= expected or (id(pub), expected) in \
                    self._given_up:
                continue
            def matched(p: Any = pub, n: int = expected) -> bool:
                return bool(p.get_subscription_count() >= n)
            try:
                self.wait(matched, self.timeout, f"{expected} local reader(s) of {pub.topic_name}")
            except AssertionError:
                self._given_up.add((id(pub), expected))
                self.unmatched.append(f"{node.get_name()}: {pub.topic_name}")
                node.get_logger().warning(
                    f"{pub.topic_name}: {expected - pub.get_subscription_count()} local "
                    f"reader(s) did not match in {self.timeout} s (incompatible QoS?)")


def timer_due(nodes: list[Node]) -> bool:
    """Whether a timer of ``nodes`` is ready to fire now (on its own clock)."""
    for node in nodes:
        for timer in node.timers:
            with timer.handle:
                if timer.handle.is_timer_ready():
                    return True
    return False


def check_synchronous_delivery(node: Node, wait: Callable[[Callable[[], bool], float, str],
                                                          None]) -> None:
    """Raise RuntimeError unless a message ``node`` publishes is in its reader's queue when
    ``publish`` returns (Fast DDS intra-process delivery turned off, or another RMW): a
    stepped run would then outrun its own streams. ``wait(predicate, timeout, what)`` spins
    until the reader has matched."""
    publisher = node.create_publisher(ClockMsg, DELIVERY_CHECK_TOPIC, 1)
    reader = node.create_subscription(ClockMsg, DELIVERY_CHECK_TOPIC, lambda _m: None, 1,
                                      raw=True)
    try:
        wait(lambda: publisher.get_subscription_count() > 0, 10.0,
             "the delivery check's reader to match")
        publisher.publish(ClockMsg())
        with reader.handle:
            taken = reader.handle.take_message(reader.msg_type, True)
    finally:
        node.destroy_subscription(reader)
        node.destroy_publisher(publisher)
    if taken is None:
        raise RuntimeError(
            "stepped execution needs synchronous intra-process delivery (Fast DDS, "
            "rmw_fastrtps_cpp, with intraprocess_delivery not turned off); a message "
            "published here was not in its reader's queue when publish returned")

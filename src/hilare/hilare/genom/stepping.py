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

import time
import weakref
from collections.abc import Callable
from typing import Any

from rclpy.duration import Duration
from rclpy.event_handler import EventHandler
from rclpy.exceptions import InvalidHandle
from rclpy.executors import (
    Executor,
    SingleThreadedExecutor,
    TimeoutException,
    await_or_execute,
)
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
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
        self.matching = LocalMatching(self.get_nodes)
        """Keeps the graph of this executor's nodes matched (see :class:`LocalMatching`)."""

    def add_node(self, node: Node) -> bool:
        added = super().add_node(node)
        if added:
            self._node_order.append(node)
            self.matching.watch(node)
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
        matching = getattr(executor, "matching", None)
        self.between_passes: Callable[[], None] = (
            matching.settle if isinstance(matching, LocalMatching) else (lambda: None))
        """Called at the end of every pass: a :class:`SteppingExecutor`'s
        :meth:`LocalMatching.settle`, for endpoints made other than through a watched node."""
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
                self.between_passes()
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
    subscription to its topic among them, each subscription every publisher, and each new
    reader of a latched topic holds the latched value, whenever an endpoint appeared.

    An endpoint created during a run (a poster reader made by a request's start codel) is
    matched by DDS discovery, in wall time, and sometimes at once: a message published before
    that completes reaches the reader a step or more later, or never, depending on the
    machine's load, and a stepped run is no longer repeatable. A node given to :meth:`watch`
    has each new endpoint matched before ``create_subscription``/``create_publisher``
    returns, so the codel that made it goes on in a settled graph; :meth:`settle`, run
    between passes, matches those a node made before it was watched. The waits poll DDS's
    counts and never spin an executor (discovery runs in DDS's own threads), so they can run
    inside a callback. A pair that never matches
    (incompatible QoS) is given up after ``timeout`` with a warning, and not waited for again.
    """

    def __init__(self, nodes: Callable[[], list[Node]],
                 timeout: float = MATCH_TIMEOUT) -> None:
        self.nodes = nodes
        self.timeout = timeout
        self._dirty = True  # an endpoint may have appeared since the last settle
        self._given_up: set[tuple[int, int]] = set()
        self.unmatched: list[str] = []
        """Endpoints (``node: topic``) that did not match a local peer in time."""

    def watch(self, node: Node) -> None:
        """Settle the graph each time ``node`` makes a publisher or a subscription."""
        make_subscription, make_publisher = node.create_subscription, node.create_publisher

        def create_subscription(*args: Any, **kwargs: Any) -> Any:
            subscription = make_subscription(*args, **kwargs)
            self._dirty = True
            self.settle()
            return subscription

        def create_publisher(*args: Any, **kwargs: Any) -> Any:
            publisher = make_publisher(*args, **kwargs)
            self._dirty = True
            self.settle()
            return publisher

        node.create_subscription = create_subscription  # type: ignore[method-assign]
        node.create_publisher = create_publisher  # type: ignore[method-assign]
        self._dirty = True  # for the endpoints it made before

    def settle(self) -> None:
        """Wait for the matches the endpoints made since the last call need (a flag check
        when none was: this runs at the end of every pass)."""
        if not self._dirty:
            return
        self._dirty = False
        nodes = self.nodes()
        publishers = [(node, pub) for node in nodes for pub in node.publishers]
        subscriptions = [(node, sub) for node in nodes for sub in node.subscriptions]
        readers: dict[str, int] = {}
        writers: dict[str, int] = {}
        for _, sub in subscriptions:
            readers[sub.topic_name] = readers.get(sub.topic_name, 0) + 1
        for _, pub in publishers:
            writers[pub.topic_name] = writers.get(pub.topic_name, 0) + 1
        # Both sides: a reliable reader drops a sample from a writer it has not matched yet
        # (a latched value sent at the writer's match), and gets it again only by a later
        # repair, in wall time.
        for node, pub in publishers:
            self._await(node, pub, "reader", pub.get_subscription_count,
                        readers.get(pub.topic_name, 0))
        for node, sub in subscriptions:
            self._await(node, sub, "writer", sub.get_publisher_count,
                        writers.get(sub.topic_name, 0))
        # A latched writer sends its history to a new reader after the match, from a DDS
        # thread; the reader's acknowledgement says the value is in its queue.
        for node, pub in publishers:
            if pub.qos_profile.durability != DurabilityPolicy.TRANSIENT_LOCAL:
                continue
            if not pub.wait_for_all_acked(Duration(seconds=self.timeout)):
                node.get_logger().warning(
                    f"{pub.topic_name}: a local reader did not acknowledge the latched value "
                    f"in {self.timeout} s")

    def _await(self, node: Node, endpoint: Any, peer: str, count: Callable[[], int],
               expected: int) -> None:
        if count() >= expected or (id(endpoint), expected) in self._given_up:
            return
        if not _poll(lambda: count() >= expected, self.timeout):
            self._given_up.add((id(endpoint), expected))
            self.unmatched.append(f"{node.get_name()}: {endpoint.topic_name}")
            node.get_logger().warning(
                f"{endpoint.topic_name}: {expected - count()} local {peer}(s) did not match "
                f"in {self.timeout} s (incompatible QoS?)")


def _poll(condition: Callable[[], bool], timeout: float) -> bool:
    """Wait (wall time, no executor) until ``condition`` holds; False after ``timeout``."""
    deadline = time.monotonic() + timeout
    while not condition():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.0002)
    return True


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

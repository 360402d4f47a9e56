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

import ctypes
import inspect
import sys
import threading
import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from operator import attrgetter
from typing import Any, Optional

from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.duration import Duration
from rclpy.event_handler import EventHandler
from rclpy.exceptions import InvalidHandle
from rclpy.executors import (
    Executor,
    ExternalShutdownException,
    ShutdownException,
    SingleThreadedExecutor,
    TimeoutException,
    await_or_execute,
)
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy
from rclpy.subscription import Subscription
from rclpy.task import Task
from rclpy.timer import Timer
from rosgraph_msgs.msg import Clock as ClockMsg

MAX_TAKEN_PER_CALLBACK = 64
"""Messages one subscription handler takes at most (a sonar cycle is 32)."""
MAX_HANDLERS_PER_SPIN = 12_800
"""Handlers one :meth:`QuiescentSpinner.spin` runs at most before it gives up on quiescence (a
livelock guard: a step of the full suite runs a few dozen)."""
DELIVERY_CHECK_TOPIC = "/_hilare/delivery_check"
MATCH_TIMEOUT = 2.0
"""[s] of wall time :class:`LocalMatching` waits for a publisher to match a local reader."""
PR_SET_TIMERSLACK = 29  # prctl(2), <linux/prctl.h>
TIGHT_TIMER_SLACK_NS = 1
"""Timer slack of a thread that runs passes: Fast DDS's zero-timeout wait arms a timer that
Linux lets expire up to the slack late (50 µs by default), which tripled a pass's wall time."""


class SteppingExecutor(SingleThreadedExecutor):
    """rclpy's single-threaded executor, with four changes for stepped runs.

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
    - :meth:`run_pass` makes rclpy's pass (what ``wait_for_ready_callbacks`` yields between
      two ``TimeoutException``) in one call, for :class:`QuiescentSpinner`: same entities,
      same order, at a fraction of the cost (see its docstring).
    """

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._node_order: list[Node] = []
        self.matching = LocalMatching(self.get_nodes)
        """Keeps the graph of this executor's nodes matched (see :class:`LocalMatching`)."""
        self._plan: Optional[_PassPlan] = None  # None: an entity came or went since
        self._wait_set: Any = None
        self._wait_set_size: tuple[int, ...] = ()
        self._tight_threads: set[int] = set()

    def add_node(self, node: Node) -> bool:
        added = super().add_node(node)
        if added:
            self._node_order.append(node)
            self._plan = None
            self.matching.watch(node)
        return added

    def remove_node(self, node: Node) -> None:
        super().remove_node(node)
        self._plan = None
        if node in self._node_order:
            self._node_order.remove(node)

    def wake(self) -> None:
        # rclpy's nodes call this whenever they create or destroy an entity
        self._plan = None
        super().wake()

    def shutdown(self, timeout_sec: Optional[float] = None) -> bool:
        self._plan = None
        self._wait_set = None
        return super().shutdown(timeout_sec)

    def get_nodes(self) -> list[Node]:
        with self._nodes_lock:
            return [node for node in self._node_order if node in self._nodes]

    def can_execute(self, entity: Any) -> bool:
        # called for every entity of every node at every pass: kept to one expression
        return (entity.__class__ is not EventHandler and not entity._executor_event
                and entity.callback_group.can_execute(entity))

    def _take_messages(self, sub: Subscription) -> Optional[list[tuple[Any, ...]]]:
        """The callback arguments of up to :data:`MAX_TAKEN_PER_CALLBACK` queued messages."""
        taken: list[tuple[Any, ...]] = []
        message_only = sub._callback_type is Subscription.CallbackType.MessageOnly
        try:
            with sub.handle:
                take, msg_type, raw = sub.handle.take_message, sub.msg_type, sub.raw
                while len(taken) < MAX_TAKEN_PER_CALLBACK:
                    info = take(msg_type, raw)
                    if info is None:
                        break
                    taken.append(info[:1] if message_only else info)
        except InvalidHandle:  # destroyed meanwhile, as rclpy's own take tolerates
            return None
        return taken

    def _take_subscription(self, sub: Subscription) -> Any:
        taken = self._take_messages(sub)
        if not taken:
            return None

        async def _execute() -> None:
            for args in taken:
                await await_or_execute(sub.callback, *args)
        return _execute

    # ----------------------------------------------------------------- one pass
    def run_pass(self, budget: int, tasks_run: weakref.WeakSet[Task]) -> tuple[int, bool]:
        """One pass of rclpy's ``wait_for_ready_callbacks`` with a zero timeout, run.

        Returns how many handlers ran (at most ``budget``) and whether one of them was new
        or a resumed coroutine that finished (``tasks_run`` holds the tasks run before).
        The order is rclpy's: pending tasks newest first; then, over one wait set, the ready
        waitables (actions) of every node; then node by node its ready timers,
        subscriptions, guard conditions, clients and services. What differs is the cost:
        the entity lists are gathered again only when a node made or destroyed one
        (:meth:`wake`), one wait set is cleared and refilled instead of being allocated,
        and a timer or a subscription with a plain callback runs at once instead of through
        a ``Task`` and a coroutine. An entity destroyed by an earlier handler of the pass is
        skipped, as rclpy skips it.
        """
        if self._is_shutdown:
            raise ShutdownException()
        ran = 0
        fresh = False

        def run(task: Task) -> None:
            nonlocal ran, fresh
            resumed = task in tasks_run
            if not resumed:
                tasks_run.add(task)
            task()
            ran += 1
            # a resumed coroutine that still waits has had nothing new to act on
            fresh = fresh or not resumed or task.done()
            exception = task.exception()
            if exception is not None:
                raise exception

        plan = self._plan or self._make_plan()
        with self._tasks_lock:
            tasks = list(self._tasks)
        if tasks:
            for task, _entity, node in reversed(tasks):
                if (not task.executing() and not task.done()
                        and (node is None or node in plan.nodes)):
                    if ran >= budget:
                        return ran, fresh
                    run(task)
            with self._tasks_lock:
                self._tasks = [t for t in self._tasks
                               if not t[0].done() and not t[0].cancelled()]
            plan = self._plan or self._make_plan()  # a task may have made an entity

        if threading.get_ident() not in self._tight_threads:
            self._tight_threads.add(threading.get_ident())
            tighten_timer_slack()
        busy = plan.busy_entities()
        wait_set, timers_ready, subs_ready, clients_ready, services_ready = self.wait_once(
            plan, busy)

        waited = self._plan  # still current: no handler has run since the wait
        # a waitable is ready only if one of its own entities is: when every ready entity is
        # a node's own, asking each waitable (8 calls under a lock per pass) is skipped
        waitables_may_be_ready = plan.waitables_hidden or not (
            timers_ready <= plan.node_pointers and subs_ready <= plan.node_pointers
            and clients_ready <= plan.node_pointers and services_ready <= plan.node_pointers)
        for node_plan in plan.per_node if waitables_may_be_ready else ():
            for wt in node_plan.waitables:
                if wt in busy or (self._plan is not waited and not _still_in(wt, node_plan)):
                    continue
                if wt.is_ready(wait_set) and wt.callback_group.can_execute(wt):
                    if ran >= budget:
                        return ran, fresh
                    run(self._make_handler(wt, node_plan.node, self._take_waitable))

        for node_plan in plan.per_node:
            node = node_plan.node
            if timers_ready:
                for tmr, pointer, callback, coroutine in node_plan.timers:
                    if pointer not in timers_ready or tmr in busy or (
                            self._plan is not waited and not _still_in(tmr, node_plan)):
                        continue
                    if tmr.handle.is_timer_ready() and tmr.callback_group.can_execute(tmr):
                        if ran >= budget:
                            return ran, fresh
                        if _is_coroutine(tmr.callback, callback, coroutine):
                            run(self._make_handler(tmr, node, self._take_timer))
                        else:
                            self._run_timer(tmr)
                            ran += 1
                            fresh = True
            if subs_ready:
                for sub, pointer, callback, coroutine in node_plan.subscriptions:
                    if pointer not in subs_ready or sub in busy or (
                            self._plan is not waited and not _still_in(sub, node_plan)):
                        continue
                    if sub.callback_group.can_execute(sub):
                        if ran >= budget:
                            return ran, fresh
                        if _is_coroutine(sub.callback, callback, coroutine):
                            run(self._make_handler(sub, node, self._take_subscription))
                        else:
                            self._run_subscription(sub)
                            ran += 1
                            fresh = True
            for gc in node_plan.guards:
                if (gc._executor_triggered and gc.callback_group.can_execute(gc)
                        and (self._plan is waited or _still_in(gc, node_plan))):
                    if ran >= budget:
                        return ran, fresh
                    run(self._make_handler(gc, node, self._take_guard_condition))
            for kind, ready, take in ((node_plan.clients, clients_ready, self._take_client),
                                      (node_plan.services, services_ready,
                                       self._take_service)):
                if not ready:
                    continue
                for entity, pointer in kind:
                    if pointer not in ready or entity in busy or (
                            self._plan is not waited and not _still_in(entity, node_plan)):
                        continue
                    if entity.callback_group.can_execute(entity):
                        if ran >= budget:
                            return ran, fresh
                        run(self._make_handler(entity, node, take))
        return ran, fresh

    def wait_once(self, plan: _PassPlan, busy: frozenset[Any]
                  ) -> tuple[Any, set[int], set[int], set[int], set[int]]:
        """Fill the wait set, wait with a zero timeout, mark the ready guard conditions;
        the wait set and the pointers of the ready timers, subscriptions, clients and
        services. The part of a pass that is not the handlers (timed by the benchmarks)."""
        wait_set = self._fill_wait_set(plan, busy)
        wait_set.wait(0)
        if self._is_shutdown:
            raise ShutdownException()
        if not self._context.ok():
            raise ExternalShutdownException()
        get_ready = wait_set.get_ready_entities
        if plan.guards:
            guards_ready = set(get_ready("guard_condition"))
            for gc in plan.guards:
                if gc not in busy and gc.handle.pointer in guards_ready:
                    gc._executor_triggered = True
        return (wait_set, set(get_ready("timer")), set(get_ready("subscription")),
                set(get_ready("client")), set(get_ready("service")))

    def _run_timer(self, tmr: Timer) -> None:
        """What rclpy's timer handler does, without its Task: the callback is not a
        coroutine, so it ends before this returns."""
        group = tmr.callback_group
        if not group.beginning_execution(tmr):
            return
        with self._work_tracker:
            try:
                try:
                    with tmr.handle:
                        tmr.handle.call_timer()
                except InvalidHandle:  # destroyed meanwhile, as rclpy's own take tolerates
                    return
                tmr.callback()
            finally:
                group.ending_execution(tmr)

    def _run_subscription(self, sub: Subscription) -> None:
        """What the subscription handler does (every queued message, in order), without its
        Task: the callback is not a coroutine."""
        group = sub.callback_group
        if not group.beginning_execution(sub):
            return
        with self._work_tracker:
            try:
                for args in self._take_messages(sub) or ():
                    sub.callback(*args)
            finally:
                group.ending_execution(sub)

    def _make_plan(self) -> _PassPlan:
        plan = _PassPlan(nodes=self.get_nodes())
        for node in plan.nodes:
            node_plan = _NodePlan(
                node=node,
                timers=[(t, t.handle.pointer, t.callback, inspect.iscoroutinefunction(t.callback))
                        for t in node.timers],
                subscriptions=[(s, s.handle.pointer, s.callback,
                                inspect.iscoroutinefunction(s.callback))
                               for s in node.subscriptions],
                guards=list(node.guards),
                clients=[(c, c.handle.pointer) for c in node.clients],
                services=[(s, s.handle.pointer) for s in node.services],
                waitables=[w for w in node.waitables if w.__class__ is not EventHandler])
            plan.per_node.append(node_plan)
            plan.timers.extend(t[0] for t in node_plan.timers)
            plan.subscriptions.extend(s[0] for s in node_plan.subscriptions)
            plan.guards.extend(node_plan.guards)
            plan.clients.extend(c for c, _ in node_plan.clients)
            plan.services.extend(s for s, _ in node_plan.services)
            plan.waitables.extend((w, w.get_num_entities()) for w in node_plan.waitables)
        plan.entities = [*plan.timers, *plan.subscriptions, *plan.guards, *plan.clients,
                         *plan.services, *(w for w, _ in plan.waitables)]
        groups = list({id(e.callback_group): e.callback_group
                       for e in plan.entities}.values())
        plan.exclusive_groups = [g for g in groups
                                 if g.__class__ is MutuallyExclusiveCallbackGroup]
        plan.other_groups = any(g.__class__ not in (MutuallyExclusiveCallbackGroup,
                                                    ReentrantCallbackGroup) for g in groups)
        plan.contents = _WaitSetContents.of(plan, plan.entities)
        plan.node_pointers = {pointer for n in plan.per_node
                              for kind in (n.timers, n.subscriptions, n.clients, n.services)
                              for _, pointer, *_ in kind}
        plan.waitables_hidden = any(count.num_guard_conditions or count.num_events
                                    for _, count in plan.waitables)
        self._plan = plan
        return plan

    def _fill_wait_set(self, plan: _PassPlan, busy: frozenset[Any]) -> Any:
        """The executor's wait set, cleared and filled with the entities of ``plan`` that
        are not ``busy`` (made anew only when their numbers change)."""
        filled = plan.contents
        if busy or filled is None:
            filled = _WaitSetContents.of(plan, [e for e in plan.entities if e not in busy])
        if self._wait_set is None or self._wait_set_size != filled.size:
            self._wait_set = _rclpy.WaitSet(*filled.size, self._context.handle)
            self._wait_set_size = filled.size
        wait_set = self._wait_set
        wait_set.clear_entities()
        for add, handles in ((wait_set.add_subscription, filled.subscriptions),
                             (wait_set.add_client, filled.clients),
                             (wait_set.add_service, filled.services),
                             (wait_set.add_timer, filled.timers)):
            for handle in handles:
                add(handle)
        for gc in filled.guards:
            if gc._executor_triggered:  # retrigger one triggered but not handled, as rclpy
                gc.trigger()
            wait_set.add_guard_condition(gc.handle)
        for waitable in filled.waitables:
            waitable.add_to_wait_set(wait_set)
        return wait_set


@dataclass
class _WaitSetContents:
    """What a wait set holds: handles, guard conditions, waitables, and its size."""

    subscriptions: list[Any]
    clients: list[Any]
    services: list[Any]
    timers: list[Any]
    guards: list[Any]
    waitables: list[Any]
    size: tuple[int, ...]
    """Subscriptions, guard conditions, timers, clients, services, events."""

    @classmethod
    def of(cls, plan: _PassPlan, entities: list[Any]) -> _WaitSetContents:
        """The contents for those of ``plan``'s entities in ``entities``."""
        chosen = {id(e) for e in entities}

        def handles(kind: list[Any]) -> list[Any]:
            return [e.handle for e in kind if id(e) in chosen]
        contents = cls(
            subscriptions=handles(plan.subscriptions), clients=handles(plan.clients),
            services=handles(plan.services), timers=handles(plan.timers),
            guards=[g for g in plan.guards if id(g) in chosen],
            waitables=[w for w, _ in plan.waitables if id(w) in chosen], size=())
        size = [len(contents.subscriptions), len(contents.guards), len(contents.timers),
                len(contents.clients), len(contents.services), 0]
        for waitable, count in plan.waitables:
            if id(waitable) in chosen:
                size[0] += count.num_subscriptions
                size[1] += count.num_guard_conditions
                size[2] += count.num_timers
                size[3] += count.num_clients
                size[4] += count.num_services
                size[5] += count.num_events
        contents.size = tuple(size)
        return contents


@dataclass
class _NodePlan:
    """One node's entities as a pass visits them (timers, subscriptions, clients and services
    with the pointer the wait set reports them by)."""

    node: Node
    timers: list[tuple[Any, int, Any, bool]]
    """With the callback and whether it is a coroutine function (``inspect`` takes
    microseconds to tell)."""
    subscriptions: list[tuple[Any, int, Any, bool]]
    guards: list[Any]
    clients: list[tuple[Any, int]]
    services: list[tuple[Any, int]]
    waitables: list[Any]


@dataclass
class _PassPlan:
    """Every entity a pass waits on, gathered once per change of the graph."""

    nodes: list[Node]
    per_node: list[_NodePlan] = field(default_factory=list)
    timers: list[Any] = field(default_factory=list)
    subscriptions: list[Any] = field(default_factory=list)
    guards: list[Any] = field(default_factory=list)
    clients: list[Any] = field(default_factory=list)
    services: list[Any] = field(default_factory=list)
    waitables: list[tuple[Any, Any]] = field(default_factory=list)
    """With the number of entities of each kind each puts in a wait set."""
    entities: list[Any] = field(default_factory=list)
    exclusive_groups: list[MutuallyExclusiveCallbackGroup] = field(default_factory=list)
    other_groups: bool = False
    """A group neither mutually exclusive nor reentrant: asked entity by entity."""
    contents: Optional[_WaitSetContents] = None
    """The wait set's contents when no entity is busy."""
    node_pointers: set[int] = field(default_factory=set)
    """Wait-set pointers of the nodes' own timers, subscriptions, clients and services (a
    ready pointer outside them is a waitable's)."""
    waitables_hidden: bool = False
    """A waitable waits on guard conditions or events, whose readiness is not told apart:
    every waitable is asked at every pass."""

    def busy_entities(self) -> frozenset[Any]:
        """Entities rclpy's ``can_execute`` would leave out of the wait set now: a handler
        made but not run, or a mutually exclusive group already executing (a coroutine that
        awaits). Usually none, checked group by group."""
        if (not self.other_groups
                and all(g._active_entity is None for g in self.exclusive_groups)
                and not any(map(_EXECUTOR_EVENT, self.entities))):
            return frozenset()
        return frozenset(e for e in self.entities
                         if e._executor_event or not e.callback_group.can_execute(e))


def tighten_timer_slack() -> bool:
    """Set the calling thread's timer slack to :data:`TIGHT_TIMER_SLACK_NS` (Linux only);
    whether it was set. Timed waits of the thread then end when due, not up to 50 µs later."""
    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        return bool(libc.prctl(PR_SET_TIMERSLACK, TIGHT_TIMER_SLACK_NS, 0, 0, 0) == 0)
    except (OSError, AttributeError):
        return False


_EXECUTOR_EVENT = attrgetter("_executor_event")


def _is_coroutine(callback: Any, planned: Any, planned_is_coroutine: bool) -> bool:
    """Whether ``callback`` is a coroutine function, known from the plan unless it changed."""
    if callback is planned:
        return planned_is_coroutine
    return inspect.iscoroutinefunction(callback)


def _still_in(entity: Any, node_plan: _NodePlan) -> bool:
    """Whether ``entity`` is still one of its node's (a handler of the pass may have destroyed
    it; rclpy iterates the node's live lists)."""
    node = node_plan.node
    return any(entity is e for e in (*node.timers, *node.subscriptions, *node.guards,
                                     *node.clients, *node.services, *node.waitables))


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
        if isinstance(self.executor, SteppingExecutor):
            return self.spin_by_passes(self.executor)
        return self.spin_by_handlers()

    def spin_by_handlers(self) -> int:
        """:meth:`spin` on any executor: one ``wait_for_ready_callbacks`` per handler."""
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

    def spin_by_passes(self, executor: SteppingExecutor) -> int:
        """:meth:`spin` by whole passes (:meth:`SteppingExecutor.run_pass`): the handlers
        :meth:`spin_by_handlers` runs, in its order, for less."""
        ran = 0
        while ran < MAX_HANDLERS_PER_SPIN:
            count, fresh = executor.run_pass(MAX_HANDLERS_PER_SPIN - ran, self._tasks_run)
            ran += count
            if ran >= MAX_HANDLERS_PER_SPIN:
                break
            self.between_passes()
            if not fresh:
                return ran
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

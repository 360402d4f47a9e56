"""Replay a recording into nodes of this process on the recording's own time, deterministically.

``hilare replay`` (:class:`hilare.recording.replay.PlayerNode`) paces messages by the wall
clock: on a loaded machine the nodes it feeds see some of them a cycle earlier or later than
the recorded run did. :class:`SteppedReplay` owns time instead, as the in-process simulator
does: it drives the clocks of the nodes it is given and, for each recorded instant t,

1. advances their time step by step up to t, running the graph to quiescence at every step
   where a timer falls due (:mod:`hilare.genom.stepping`);
2. publishes every message logged at t (its recorded bytes, with the recorded QoS) and runs
   the graph to quiescence again.

A module's message logged at t was written during the original step at t, by a callback of
that step: the timers of t had fired before it arrived, and they fire before it arrives here
too. The simulator's own streams (``/scan``, ``/sonar``, ``/odom``...) were published at the
start of the step instead, before its timers ran: name them in ``early_topics`` and they go
out before the instant's timers fire, as they did. Replaying the same recording
twice gives the same run, whatever the machine's load, and a replay goes as fast as the
nodes compute. Recordings made on simulated time (the scenario runner's ``--record``) carry
log times on the simulator's step grid, which is what ``step`` should be.
"""

from __future__ import annotations

from collections.abc import Collection, Iterator
from typing import Optional

from rclpy.clock import Clock, ROSClock
from rclpy.time_source import TimeSource
from rosgraph_msgs.msg import Clock as ClockMsg

from hilare.genom.stepping import LocalMatching, QuiescentSpinner, SteppingExecutor, timer_due
from hilare.recording.bag_source import BagMessage, BagSource, plan_messages, plan_replay
from hilare.recording.replay import publisher_specs
from hilare.recording.replay_options import ReplayOptions
from hilare.testing import RosHarness

NODE_NAME = "hilare_stepped_replay"
DEFAULT_STEP_NS = 10_000_000
"""[ns] the in-process simulator's physics step (``hilare_sim`` ``step`` 0.01 s)."""


def stepping_harness(domain_id: Optional[int] = None) -> RosHarness:
    """A private context whose executor suits a stepped replay."""
    return RosHarness(domain_id=domain_id,
                      executor_factory=lambda context: SteppingExecutor(context=context))


class SteppedReplay:
    """The messages of a recording, published into ``harness``'s nodes on recorded time.

    Args:
        harness: the context and executor of the nodes under replay; its executor should be
            a :class:`~hilare.genom.stepping.SteppingExecutor` (:func:`stepping_harness`).
        source: the recording (:func:`hilare.recording.bag_source.open_recording`).
        options: topics, exclusions, remaps and time window, as for ``hilare replay``
            (rate, loop, clock and pause options do not apply).
        step_ns: the step in which time advances between recorded instants.
        early_topics: recorded topics published at the start of an instant, before its
            timers fire (the simulator's streams); the others after.
        start_ns: the replayed time the driven clocks start at, before the window; by
            default the window's start on the step grid. A node's periodic timers count
            from the time its clock is attached: choose it to give them the phase they had
            in the recorded run.
    """

    def __init__(self, harness: RosHarness, source: BagSource, options: ReplayOptions,
                 step_ns: int = DEFAULT_STEP_NS,
                 early_topics: Collection[str] = (), start_ns: Optional[int] = None) -> None:
        if step_ns <= 0:
            raise ValueError(f"step_ns must be positive, got {step_ns}")
        self.harness = harness
        self.source = source
        self.options = options
        self.step_ns = step_ns
        self.early_topics = frozenset(early_topics)
        self.plan = plan_replay(source, options)
        self.specs = publisher_specs(source, self.plan, options)
        self.node = harness.node(NODE_NAME)
        for spec in self.specs:
            if spec.warning:
                self.node.get_logger().warning(spec.warning)
        self.publishers = {spec.topic: self.node.create_publisher(spec.msg_class, spec.output,
                                                                  spec.qos)
                           for spec in self.specs}
        self.outputs = {spec.topic: spec.output for spec in self.specs}
        # a reader made during the run (a module's poster reader, made by a request) is
        # matched by DDS in wall time: wait for it, replayed time standing still, before a
        # message it must receive is published (LocalMatching, between passes too)
        if not isinstance(harness.executor, SteppingExecutor):
            raise TypeError("a stepped replay needs a SteppingExecutor (stepping_harness())")
        self.matching: LocalMatching = harness.executor.matching
        self.spinner = QuiescentSpinner(harness.executor)
        self._time_source = TimeSource()
        self._time_source.ros_time_is_active = True
        if start_ns is None:
            start_ns = self.plan.first_ns - self.plan.first_ns % step_ns
        if start_ns > self.plan.first_ns:
            raise ValueError(f"start_ns {start_ns} is after the window's start "
                             f"{self.plan.first_ns}")
        self.now_ns = start_ns
        """Recorded time reached [ns]."""
        self.published = 0
        self._instant_iterator: Optional[Iterator[tuple[int, list[BagMessage]]]] = None
        self._held: Optional[tuple[int, list[BagMessage]]] = None
        self.finished = False
        """Every message of the window has been published."""
        self._set_time(self.now_ns)

    @property
    def unmatched(self) -> list[str]:
        """Endpoints (``node: topic``) that did not match a local peer in time."""
        return self.matching.unmatched

    def drive_clock(self, clock: Clock) -> None:
        """Make ``clock`` (a node's) follow the replay's time. Attach a node's clock before
        it creates time-dependent state, as with the in-process simulator."""
        if not isinstance(clock, ROSClock):
            raise TypeError(f"only a ROS clock can follow replayed time, got {clock!r}")
        self._time_source.attach_clock(clock)
        self._set_time(self.now_ns)

    def _set_time(self, ns: int) -> None:
        msg = ClockMsg()
        msg.clock.sec, msg.clock.nanosec = divmod(ns, 1_000_000_000)
        self._time_source.clock_callback(msg)

    def advance_to(self, ns: int) -> None:
        """Advance time to ``ns`` step by step (and to ``ns`` itself if it is off the grid),
        running the graph wherever a timer falls due."""
        self._advance_before(ns)
        if self.now_ns < ns:
            self._step_to(ns)

    def _advance_before(self, ns: int) -> None:
        while self.now_ns + self.step_ns < ns:
            self._step_to(self.now_ns + self.step_ns)

    def _step_to(self, ns: int) -> None:
        self.now_ns = ns
        self._set_time(ns)
        if timer_due(self.harness.nodes):
            self.spinner.spin()

    def _instants(self) -> Iterator[tuple[int, list[BagMessage]]]:
        batch: list[BagMessage] = []
        for message in plan_messages(self.source, self.plan, self.options.republish_latched):
            if batch and message.log_time != batch[0].log_time:
                yield batch[0].log_time, batch
                batch = []
            batch.append(message)
        if batch:
            yield batch[0].log_time, batch

    def run(self, until_ns: Optional[int] = None) -> int:
        """Replay the window (up to ``until_ns`` of recorded time if given); returns how many
        messages were published."""
        start = self.published
        self.spinner.spin()  # requests sent before the start
        if self._instant_iterator is None:
            self._instant_iterator = self._instants()
        while True:
            if self._held is not None:
                instant, batch = self._held
                self._held = None
            else:
                try:
                    instant, batch = next(self._instant_iterator)
                except StopIteration:
                    self.finished = True
                    break
            if until_ns is not None and instant > until_ns:
                self._held = (instant, batch)
                break
            early = [m for m in batch if m.topic in self.early_topics]
            late = [m for m in batch if m.topic not in self.early_topics]
            self._advance_before(instant)
            if self.now_ns < instant:
                self.now_ns = instant
                self._set_time(instant)
            self.matching.settle()
            for message in early:
                self.publishers[message.topic].publish(message.data)
            self.spinner.spin()  # the instant's timers, then what they made ready
            # after the timers: a reader they made (a request's start codel) is matched by now
            for message in late:
                self.publishers[message.topic].publish(message.data)
            self.published += len(batch)
            self.spinner.spin()
        return self.published - start

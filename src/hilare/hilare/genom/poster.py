"""Posters on ROS 2 topics: one writer, many readers, latest value only, dated.

Every poster uses :data:`POSTER_QOS` on both ends (reliable, transient-local, keep-last 1), so
a reader that arrives late still gets the last value, as a shared-memory read would (digest
``seed-architecture.md`` §1.6). A reader only caches; codels read the cache when they run.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Generic, Optional, TypeVar

from rclpy.callback_groups import CallbackGroup
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    LivelinessPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.time import Time

POSTER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
"""The one QoS of every poster, writer and reader alike."""

CONTROL_LEASE_SEC = 0.5
"""[s] the control poster's writer offers this liveliness lease: DDS asserts it for the live
process (AUTOMATIC, whatever the module writes), so a reader asking a lease learns within it
that the module's process is gone (SIGKILL says no goodbye; discovery forgets a dead
participant only after its own lease, 20 s by default)."""

CONTROL_POSTER_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=1,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
    liveliness=LivelinessPolicy.AUTOMATIC,
    liveliness_lease_duration=Duration(seconds=CONTROL_LEASE_SEC),
)
"""``~/control``: a poster whose liveliness tells clients that its module lives."""

STREAM_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST,
    depth=10,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
"""Sensor and command streams that are not posters (``/odom``, ``/scan``, ``/sim/truth``...):
reliable so nothing is lost in process, volatile (a late reader waits for the next sample)."""

FUTURE_TOLERANCE = 1.0
"""[s] data dated more than this after the reader's clock predates a backward jump of that
clock (a replay loop started over): it is not fresh, and newer data replaces it. /clock
reaches every process of a run within milliseconds, so fresh data is never this far ahead."""

MsgT = TypeVar("MsgT")


def stamp_seconds(msg: Any) -> Optional[float]:
    """The header stamp of ``msg`` in seconds, or None when it has no (non-zero) stamp."""
    header = getattr(msg, "header", None)
    if header is None:
        return None
    stamp = header.stamp
    if stamp.sec == 0 and stamp.nanosec == 0:
        return None
    return stamp.sec + stamp.nanosec * 1e-9


class PosterWriter(Generic[MsgT]):
    """The owning module's end of a poster."""

    def __init__(self, node: Node, topic: str, msg_type: type[MsgT],
                 qos: QoSProfile = POSTER_QOS) -> None:
        self.node = node
        self.msg_type = msg_type
        self.publisher = node.create_publisher(msg_type, topic, qos)
        self.topic = self.publisher.topic_name
        self.writes = 0
        self.last: Optional[MsgT] = None

    def write(self, msg: MsgT, stamp: Optional[Time] = None) -> None:
        """Publish ``msg``; its header stamp (the data's date) is set to ``stamp`` when given,
        else to now when it has none."""
        header = getattr(msg, "header", None)
        if header is not None:
            if stamp is not None:
                header.stamp = stamp.to_msg()
            elif header.stamp.sec == 0 and header.stamp.nanosec == 0:
                header.stamp = self.node.get_clock().now().to_msg()
        self.publisher.publish(msg)
        self.writes += 1
        self.last = msg

    def destroy(self) -> None:
        """Remove the publisher."""
        self.node.destroy_publisher(self.publisher)


class PosterReader(Generic[MsgT]):
    """A client's end of a poster: caches the latest value and tells its age.

    The age is the reader's clock now minus the data's header stamp (the time of reception for
    messages without a stamp). A value whose stamp is older than the cached one is rejected
    and counted, unless the clock itself went back (a replay loop), which resets the cache.
    After such a jump, a cached value (or one delivered late from before the jump) is dated
    in the reader's future: it is stale (:data:`FUTURE_TOLERANCE`), never fresh for the
    length of the jump, and the first value of the new run replaces it.
    """

    def __init__(
        self,
        node: Node,
        topic: str,
        msg_type: type[MsgT],
        on_update: Optional[Callable[[MsgT], None]] = None,
        callback_group: Optional[CallbackGroup] = None,
        qos: QoSProfile = POSTER_QOS,
    ) -> None:
        self.node = node
        self.msg_type = msg_type
        self.on_update = on_update
        self.value: Optional[MsgT] = None
        self.data_time: Optional[float] = None
        self.received_time: Optional[float] = None
        self.received = 0
        self.rejected = 0
        self.subscription = node.create_subscription(
            msg_type, topic, self._receive, qos, callback_group=callback_group
        )
        self.topic = self.subscription.topic_name

    def _now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def _receive(self, msg: MsgT) -> None:
        now = self._now()
        stamp = stamp_seconds(msg)
        clock_went_back = self.received_time is not None and now < self.received_time
        from_before_a_jump = (self.data_time is not None
                              and self.data_time > now + FUTURE_TOLERANCE)
        if clock_went_back or from_before_a_jump:
            self.value = None
            self.data_time = None
        if (
            stamp is not None
            and self.data_time is not None
            and stamp < self.data_time
        ):
            self.rejected += 1
            self.node.get_logger().warning(
                f"poster {self.topic}: out-of-order stamp {stamp:.6f} < {self.data_time:.6f} "
                f"rejected ({self.rejected} so far)",
                throttle_duration_sec=5.0,
            )
            return
        self.value = msg
        self.data_time = stamp if stamp is not None else now
        self.received_time = now
        self.received += 1
        if self.on_update is not None:
            self.on_update(msg)

    def age(self, now: Optional[float] = None) -> float:
        """Seconds since the data's date (inf when nothing was received, or when the data is
        dated after the clock went back past it)."""
        if self.data_time is None:
            return math.inf
        now = self._now() if now is None else now
        if self.data_time > now + FUTURE_TOLERANCE:
            return math.inf
        return now - self.data_time

    def is_stale(self, max_age: float, now: Optional[float] = None) -> bool:
        """True when nothing was received or the value is older than ``max_age`` seconds."""
        return self.age(now) > max_age

    def fresh(self, max_age: float, now: Optional[float] = None) -> Optional[MsgT]:
        """The cached value when it is at most ``max_age`` old, else None."""
        return None if self.is_stale(max_age, now) else self.value

    def measures_age(self, now: Optional[float] = None) -> float:
        """Seconds since the measures behind the value were taken: from the message's
        ``acquired`` stamp when it has one, else :meth:`age`. Laser re-dates the segments it
        re-expresses between scans, so their header alone hid a dead laser for as long as it
        re-expressed (0.5 s) before a reader's own timeout began."""
        age = self.age(now)
        acquired = getattr(self.value, "acquired", None)
        if acquired is None or math.isinf(age) or (acquired.sec == 0 and acquired.nanosec == 0):
            return age
        now = self._now() if now is None else now
        taken = acquired.sec + 1e-9 * acquired.nanosec
        if taken > now + FUTURE_TOLERANCE:
            return math.inf
        return max(age, now - taken)

    def fresh_measures(self, max_age: float, now: Optional[float] = None) -> Optional[MsgT]:
        """The cached value when its measures are at most ``max_age`` old, else None."""
        return None if self.measures_age(now) > max_age else self.value

    def destroy(self) -> None:
        """Stop tracking the poster."""
        self.node.destroy_subscription(self.subscription)

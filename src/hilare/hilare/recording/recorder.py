"""Record topics to a rosbag2-style MCAP directory with raw (serialized) subscriptions.

Each message's CDR bytes go straight to :class:`mcap.writer.Writer` (no deserialization), dated
with the node's clock (simulated time under ``use_sim_time``). Each topic is subscribed once a
publisher is seen, with a QoS that matches every publisher's offer (rosbag2's rule: reliable
and transient-local only when all publishers offer it), so latched posters are received.
``metadata.yaml`` is written when the recorder closes.

The write path is kept cheap (``scripts/bench_recorder.py``): the time is the node clock's
(sim time when its ROS time override is on), read without building an rclpy ``Time``
(``time.time_ns()``, the same system clock, when the override is off), and each subscription
callback drains its reader's queue (up to :data:`DRAIN_LIMIT` messages), so
that a burst (the 32 sonar readings of a cycle) costs one executor wake-up instead of one each.
The subscriptions have no QoS event handlers (rclpy's default ones, which log incompatible QoS
or types, are two more waitables per topic in every wait-set rebuild, and doubled the
recorder's CPU at five times the suite's traffic); :meth:`Recorder.discover` checks instead,
when a topic's publishers change, that each one can be received, and warns once otherwise
(:attr:`Recorder.incompatible`).

**Fast DDS profile** (:mod:`hilare.genom.transport`): ``hilare record`` loads the suite's
shared-memory profile before ``rclpy.init``, as every suite process does
(:func:`hilare.genom.runtime.run_node`). Measured with ``scripts/bench_recorder.py
--stall-test`` (the suite at 5× for 30 s from another process, the recorder's process
SIGSTOPped for 0.3 s and for 1 s; two runs each): with the profile in no process, in the
recorder's only or in the publisher's only, 410-536 messages are lost at the 0.3-s stall and
1848-2218 at the 1-s one; with it in both, none: a stalled reader's samples wait in the
writers' segments. The variable is read once per process, when its first participant is
created: an in-process recorder (the scenario runner's) shares its process's participant, and
its samples never cross a transport.
"""

from __future__ import annotations

import contextlib
import functools
import importlib
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import IO, Any, Optional

import yaml
from mcap.writer import CompressionType, Writer
from rclpy.clock import Clock
from rclpy.clock_type import ClockType
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.exceptions import InvalidHandle
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.subscription import Subscription
from rclpy.topic_endpoint_info import TopicEndpointInfo

from hilare.recording.schema import ACTION_PART, SCHEMA_ENCODING, SchemaError, message_definition

COMPRESSIONS = {"none": CompressionType.NONE, "zstd": CompressionType.ZSTD,
                "lz4": CompressionType.LZ4}
DEFAULT_EXCLUDED = frozenset({"/rosout", "/parameter_events"})
METADATA_VERSION = 9  # what Jazzy's rosbag2 writes
DISCOVERY_PERIOD = 1.0
READER_DEPTH = 10000
"""History depth of the recorder's subscriptions (keep-last; the graph carries neither the
offered depth nor the history kind): the slack a stalled recorder has before its reader drops,
e.g. 3 s of the 32-sonar bursts at five times the suite's rate. When the shared-memory
transport holds a whole stall's samples (the profile, below), they reach the reader at once on
resuming: 1000 (0.3 s of /sonar at 5×) then dropped keep-all /sonar samples after a 0.3-s
freeze (``bench_recorder.py --stall-test``), 100 was 31 ms and dropped on a loaded VM. The
history grows as it fills (Fast DDS preallocates only a few samples)."""
DRAIN_LIMIT = 1000
"""Messages one callback takes from its reader's queue after the one the executor gave it,
at most (so that a flooded topic does not starve the others)."""


class RecordingError(Exception):
    """A recording that cannot start (directory not usable, bad option)."""


def message_class(type_name: str) -> Any:
    """The Python class of ``pkg/msg/Type`` (or ``pkg/action/Action_FeedbackMessage``, the
    type of an action's feedback topic)."""
    package, kind, name = type_name.split("/")
    try:
        module = importlib.import_module(f"{package}.{kind}")
        action = ACTION_PART.match(name) if kind == "action" else None
        if action is not None:
            return getattr(getattr(module, action["action"]).Impl, action["part"])
        return getattr(module, name)
    except (ImportError, AttributeError) as exc:
        raise SchemaError(f"cannot import message type {type_name}") from exc


def _duration(nanoseconds: int) -> dict[str, int]:
    return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}


def qos_to_dict(qos: QoSProfile) -> dict[str, Any]:
    """One offered QoS profile as rosbag2 (metadata version 9) writes it."""
    return {
        "history": qos.history.name.lower(),
        "depth": int(qos.depth),
        "reliability": qos.reliability.name.lower(),
        "durability": qos.durability.name.lower(),
        "deadline": _duration(qos.deadline.nanoseconds),
        "lifespan": _duration(qos.lifespan.nanoseconds),
        "liveliness": qos.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(qos.liveliness_lease_duration.nanoseconds),
        "avoid_ros_namespace_conventions": bool(qos.avoid_ros_namespace_conventions),
    }


def adapted_qos(offers: Sequence[QoSProfile], depth: int = 100) -> QoSProfile:
    """The subscription QoS that connects to every offer and gets latched samples when all
    publishers keep them."""
    reliable = bool(offers) and all(o.reliability == ReliabilityPolicy.RELIABLE for o in offers)
    latched = bool(offers) and all(o.durability == DurabilityPolicy.TRANSIENT_LOCAL
                                   for o in offers)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=max([depth] + [int(o.depth) for o in offers]),
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def clock_reader(clock: Clock) -> Callable[[], int]:
    """A function returning ``clock.now().nanoseconds`` at a fraction of its cost (no rclpy
    ``Time`` built): for a ROS clock, ``time.time_ns()`` (rcl's system time is CLOCK_REALTIME,
    as is ``time.time_ns``) unless its ROS time override (sim time) is on."""
    handle = clock.handle
    if clock.clock_type == ClockType.SYSTEM_TIME:
        return time.time_ns
    if clock.clock_type != ClockType.ROS_TIME:
        return lambda: int(handle.get_now().nanoseconds)
    override_on = handle.get_ros_time_override_is_enabled
    time_ns = time.time_ns

    def ros_now() -> int:
        return int(handle.get_now().nanoseconds) if override_on() else time_ns()

    return ros_now


def incompatibility(type_name: str, qos: QoSProfile, info: TopicEndpointInfo) -> str:
    """Why a subscription of ``type_name`` with ``qos`` does not receive the publisher
    ``info`` (empty when it does)."""
    if info.topic_type != type_name:
        return f"it publishes {info.topic_type}, the topic is recorded as {type_name}"
    offer = info.qos_profile
    if (qos.reliability == ReliabilityPolicy.RELIABLE
            and offer.reliability == ReliabilityPolicy.BEST_EFFORT):
        return ("it offers best_effort, the recording subscribed reliable (all publishers "
                "offered reliable when it started)")
    if (qos.durability == DurabilityPolicy.TRANSIENT_LOCAL
            and offer.durability == DurabilityPolicy.VOLATILE):
        return ("it offers volatile, the recording subscribed transient_local (all publishers "
                "offered transient_local when it started)")
    return ""


def _type_hash(info: TopicEndpointInfo) -> str:
    value = getattr(info, "topic_type_hash", "")
    return str(value) if value else ""


def prepare_directory(directory: str) -> str:
    """Create ``directory`` (which must not exist or be empty); RecordingError otherwise."""
    path = os.path.abspath(directory)
    if os.path.exists(path):
        if not os.path.isdir(path):
            raise RecordingError(f"{directory} exists and is not a directory")
        if os.listdir(path):
            raise RecordingError(f"{directory} exists and is not empty; choose a new directory")
    try:
        os.makedirs(path, exist_ok=True)
        probe = os.path.join(path, ".hilare-write-test")
        with open(probe, "wb"):
            pass
        os.remove(probe)
    except OSError as exc:
        raise RecordingError(f"cannot write to {directory}: {exc.strerror or exc}") from exc
    return path


@dataclass
class TopicRecord:
    """One recorded topic: its channel, type, offers and counts."""

    name: str
    type: str
    channel_id: int
    offers: list[dict[str, Any]]
    type_hash: str
    subscription: Optional[Subscription] = None
    count: int = 0
    publishers: int = 0
    """Publishers on the topic at the last check of their offers."""


def open_output(path: str) -> IO[bytes]:
    """The recording's file (a seam: tests give it a quota to play a full disk)."""
    return open(path, "wb")  # closed by Recorder.close


class Recorder:
    """Record ``topics`` (all topics when None, found on the graph every ``discovery_period``
    seconds) of ``node``'s graph into ``directory``. Call :meth:`close` to finish the bag."""

    def __init__(
        self,
        node: Node,
        directory: str,
        topics: Optional[Iterable[str]] = None,
        compression: str = "zstd",
        chunk_size: int = 1 << 20,
        discovery_period: float = DISCOVERY_PERIOD,
        exclude: Iterable[str] = DEFAULT_EXCLUDED,
    ) -> None:
        if compression not in COMPRESSIONS:
            raise RecordingError(f"unknown compression {compression!r}: "
                                 f"one of {', '.join(COMPRESSIONS)}")
        self.node = node
        self.directory = prepare_directory(directory)
        self.compression = compression
        self.wanted: Optional[set[str]] = (
            {node.resolve_topic_name(t) for t in topics} if topics is not None else None)
        self.exclude = set(exclude)
        self.file_name = f"{os.path.basename(self.directory.rstrip(os.sep)) or 'bag'}_0.mcap"
        self.path = os.path.join(self.directory, self.file_name)
        # kept open for the whole recording, closed by close()
        try:
            self._stream: IO[bytes] = open_output(self.path)
            self.writer = Writer(self._stream, chunk_size=chunk_size,
                                 compression=COMPRESSIONS[compression])
            self.writer.start(profile="ros2", library="hilare-recorder")
        except OSError as exc:
            raise RecordingError(f"cannot write to {self.path}: {exc.strerror or exc}") from exc
        self.topics: dict[str, TopicRecord] = {}
        self._schemas: dict[str, int] = {}
        self.first_ns: Optional[int] = None
        self.last_ns: Optional[int] = None
        self.message_count = 0
        self.incompatible: dict[str, list[str]] = {}
        """Per recorded topic, why some of its publishers are not received (warned once)."""
        self.closed = False
        self.error: Optional[str] = None
        """Why the recording stopped before :meth:`close` was asked (a write that failed:
        a full disk, an I/O error); the file is closed then."""
        self._now_ns = clock_reader(node.get_clock())
        self.discover()
        self._timer = node.create_timer(discovery_period, self.discover)

    # -- discovery -----------------------------------------------------------------------

    def _schema_id(self, type_name: str) -> int:
        if type_name not in self._schemas:
            try:
                text = message_definition(type_name)
            except SchemaError as exc:
                self.node.get_logger().warning(f"recording {type_name} without schema: {exc}")
                text = ""
            self._schemas[type_name] = self.writer.register_schema(
                name=type_name, encoding=SCHEMA_ENCODING, data=text.encode("utf-8"))
        return self._schemas[type_name]

    def discover(self) -> None:
        """Subscribe to each wanted topic that has publishers and is not yet recorded."""
        if self.closed:
            return
        for name, types in self.node.get_topic_names_and_types():
            if name in self.topics:
                self._check_offers(self.topics[name])
                continue
            if not types:
                continue
            if self.wanted is not None and name not in self.wanted:
                continue
            if self.wanted is None and name in self.exclude:
                continue
            infos = [i for i in self.node.get_publishers_info_by_topic(name)
                     if i.topic_type == types[0]]
            if not infos:
                continue  # no publisher yet: its QoS is unknown
            try:
                self._subscribe(name, types[0], infos)
            except OSError as exc:  # a full chunk flushed with the channel record
                self._stop_on_write_error(exc)
                return

    def _check_offers(self, record: TopicRecord) -> None:
        """Warn once per reason when a publisher of ``record``'s topic cannot be received."""
        if record.subscription is None:
            return
        count = self.node.count_publishers(record.name)
        if count == record.publishers:
            return
        record.publishers = count
        reasons = self.incompatible.get(record.name, [])
        for info in self.node.get_publishers_info_by_topic(record.name):
            why = incompatibility(record.type, record.subscription.qos_profile, info)
            if why and why not in reasons:
                reasons.append(why)
                self.node.get_logger().warning(f"not recording a publisher of {record.name}: "
                                               f"{why}")
        if reasons:
            self.incompatible[record.name] = reasons

    def _subscribe(self, name: str, type_name: str, infos: list[TopicEndpointInfo]) -> None:
        try:
            cls = message_class(type_name)
        except SchemaError as exc:
            self.node.get_logger().warning(f"not recording {name}: {exc}")
            self.topics[name] = TopicRecord(name, type_name, -1, [], "")
            return
        offers = [qos_to_dict(i.qos_profile) for i in infos]
        channel_id = self.writer.register_channel(
            topic=name, message_encoding="cdr", schema_id=self._schema_id(type_name),
            metadata={
                "offered_qos_profiles": yaml.safe_dump(offers, sort_keys=False),
                "topic_type_hash": _type_hash(infos[0]),
            })
        record = TopicRecord(name, type_name, channel_id, offers, _type_hash(infos[0]),
                             publishers=self.node.count_publishers(name))
        self.topics[name] = record
        record.subscription = self.node.create_subscription(
            cls, name, functools.partial(self._on_raw, record),
            adapted_qos([i.qos_profile for i in infos], depth=READER_DEPTH), raw=True,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))

    # -- writing -------------------------------------------------------------------------

    def _on_raw(self, record: TopicRecord, data: bytes) -> None:
        """A subscription's callback: write ``data``, then whatever else its reader holds."""
        self._on_message(record, data)
        subscription = record.subscription
        if subscription is None:
            return
        handle, msg_type = subscription.handle, subscription.msg_type
        for _ in range(DRAIN_LIMIT):
            if self.closed:
                return
            try:
                with handle:
                    taken = handle.take_message(msg_type, True)
            except InvalidHandle:  # destroyed meanwhile (close() from another thread)
                return
            if taken is None:
                return
            self._on_message(record, taken[0])

    def _on_message(self, record: TopicRecord, data: bytes) -> None:
        if self.closed:
            return
        now = self._now_ns()
        try:
            self.writer.add_message(channel_id=record.channel_id, log_time=now, data=data,
                                    publish_time=now, sequence=record.count)
        except OSError as exc:
            self._stop_on_write_error(exc)
            return
        record.count += 1
        self.message_count += 1
        if self.first_ns is None:
            self.first_ns = now
        self.last_ns = now

    def _stop_on_write_error(self, exc: OSError) -> None:
        """A write failed (full disk, I/O error): one error, the recording stopped, the file
        closed as far as the disk allows (its complete chunks stay readable)."""
        self.error = (
            f"writing {self.path} failed: {exc.strerror or exc}; recording stopped after "
            f"{self.message_count} messages. The complete chunks are readable; once there is "
            f"room, `hilare bag reindex {self.directory}` rebuilds the summary and "
            "metadata.yaml if they are missing")
        self.node.get_logger().error(self.error)
        self.close()

    def close(self) -> None:
        """Stop recording, finish the MCAP file and write ``metadata.yaml``."""
        if self.closed:
            return
        self.closed = True
        self.node.destroy_timer(self._timer)
        for record in self.topics.values():
            if record.subscription is not None:
                self.node.destroy_subscription(record.subscription)
                record.subscription = None
        try:
            self.writer.finish()
        except OSError as exc:
            if self.error is None:  # the summary did not fit: same report as a failed write
                self._stop_on_write_error(exc)
        finally:
            # the buffered tail is lost with the disk; reported above
            with contextlib.suppress(OSError):
                self._stream.close()
        if self.error is not None:
            return  # no metadata.yaml on a failed disk: reindex writes it later
        with open(os.path.join(self.directory, "metadata.yaml"), "w", encoding="utf-8") as out:
            yaml.safe_dump(self.metadata(), out, sort_keys=False)

    def metadata(self) -> dict[str, Any]:
        """The ``metadata.yaml`` content, in the layout of Jazzy's rosbag2 (version 9)."""
        topics = [TopicSummary(r.name, r.type, r.offers, r.type_hash, r.count)
                  for r in self.topics.values() if r.channel_id >= 0]
        return bag_metadata(self.file_name, topics, self.first_ns, self.last_ns,
                            self.compression)


@dataclass
class TopicSummary:
    """What ``metadata.yaml`` says of one topic."""

    name: str
    type: str
    offers: list[dict[str, Any]]
    type_hash: str
    count: int


def bag_metadata(file_name: str, topics: Sequence[TopicSummary], first_ns: Optional[int],
                 last_ns: Optional[int], compression: str) -> dict[str, Any]:
    """``metadata.yaml`` for one MCAP file, in the layout of Jazzy's rosbag2 (version 9)."""
    start = first_ns or 0
    duration = (last_ns - start) if last_ns is not None else 0
    count = sum(t.count for t in topics)
    return {"rosbag2_bagfile_information": {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {
                "name": t.name,
                "type": t.type,
                "serialization_format": "cdr",
                "offered_qos_profiles": t.offers,
                "type_description_hash": t.type_hash,
            }, "message_count": t.count}
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{
            "path": file_name,
            "starting_time": {"nanoseconds_since_epoch": start},
            "duration": {"nanoseconds": duration},
            "message_count": count,
        }],
        "custom_data": {"hilare.mcap_chunk_compression": compression},
        "ros_distro": os.environ.get("ROS_DISTRO", "jazzy"),
    }}

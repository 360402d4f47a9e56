"""A recorded run as ``hilare plot`` draws it: trajectories, the world, sensor snapshots and
the timeline of requests and reports.

Read from a recording (:func:`hilare.recording.bag_source.open_recording`), CDR payloads
deserialised with the message classes. Trajectories, posters and the timeline are read whole;
sensor data only around the snapshot instants (through the MCAP chunk index), so a long run
costs little more than a short one.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, Optional

import numpy as np
from rclpy.serialization import deserialize_message

from hilare.models.geometry import FloatArray
from hilare.recording.bag_source import BagSource, open_recording
from hilare.recording.recorder import message_class
from hilare.recording.replay_options import ReplayError
from hilare.recording.schema import SchemaError
from hilare.viz.conversions import (
    band_sample,
    force_sample,
    header_seconds,
    odometry_pose,
    planar_pose,
    range_sample,
    scan_sample,
    segments_sample,
    specs_from_array,
    time_seconds,
)
from hilare.viz.markers import MarkerSpec
from hilare.viz.scene import (
    BandSample,
    ForceSample,
    PoseTrack,
    RangeSample,
    ScanSample,
    SegmentsSample,
)

TRUTH_TOPIC = "/sim/truth"
ODOMETRY_TOPICS = ("/loco/position", "/odom")  # first present wins
WORLD_TOPIC = "/viz/world"
SCAN_TOPIC = "/scan"
SONAR_TOPIC = "/sonar"
SEGMENT_TOPICS = {"laser": "/laser/segments", "us": "/us/segments"}
FORCE_TOPIC = "/avoid/force"
BAND_TOPIC = "/band/state"
REFERENCE_TYPE = "hilare_msgs/msg/Reference"
CONTROL_TYPE = "hilare_msgs/msg/ControlPoster"
STATUS_TYPE = "action_msgs/msg/GoalStatusArray"

MAX_SNAPSHOTS = 40
SNAPSHOT_TARGET = 6  # snapshots the automatic --every aims at
LOOKBACK = 0.3  # [s] a snapshot shows the latest sample at most this old (scan at 10 Hz)
SONAR_WINDOW = 0.1  # [s] sonar readings of the last cycles before a snapshot (20 Hz cycles)
STATUS_MATCH = 0.5  # [s] an action's final status within this of an activity's end is its own
TERMINAL_STATUS = {4: "SUCCEEDED", 5: "CANCELED", 6: "ABORTED"}  # action_msgs/GoalStatus


class PlotError(ValueError):
    """A recording that cannot be plotted; the message says why, for the user."""


@dataclass
class Snapshot:
    """What the robot sensed around one instant."""

    time: float
    scan: Optional[ScanSample] = None
    sonar: list[RangeSample] = field(default_factory=list)
    segments: dict[str, SegmentsSample] = field(default_factory=dict)
    force: Optional[ForceSample] = None
    band: Optional[BandSample] = None


@dataclass
class ActivityBar:
    """One activity of a module, from its control poster."""

    module: str
    request: str
    id: int
    start: float
    end: Optional[float]  # None: still running when the recording ended
    outcome: str  # final action status, the last report seen, or "running"

    @property
    def succeeded(self) -> bool:
        """The activity ended well."""
        return self.outcome in ("SUCCEEDED", "OK")


@dataclass
class RequestMark:
    """Requests a module handled without creating an activity (control requests, refused
    ones), seen as its control poster's request counters moving."""

    module: str
    time: float
    count: int
    report: str  # the poster's last_report name
    rejected: bool


@dataclass
class RunRecord:
    """Everything ``hilare plot`` draws."""

    path: str
    start: float
    end: float
    truth: PoseTrack
    collisions: FloatArray  # (K, 2) true positions while in collision
    min_clearance: float
    odometry: PoseTrack
    odometry_topic: str
    references: dict[str, FloatArray]  # topic -> (N, 2) set-point positions
    world_markers: list[MarkerSpec]
    snapshots: list[Snapshot]
    activities: list[ActivityBar]
    requests: list[RequestMark]
    topics: dict[str, str]  # every recorded topic and its type
    notes: list[str] = field(default_factory=list)


def nice_period(duration: float, target: int = SNAPSHOT_TARGET) -> float:
    """A round snapshot period (1, 2 or 5 × 10^k seconds) giving about ``target`` snapshots
    over ``duration`` seconds."""
    if not (math.isfinite(duration) and duration > 0.0):
        return 1.0
    raw = duration / target
    scale = 10.0 ** math.floor(math.log10(raw))
    return next(m * scale for m in (1.0, 2.0, 5.0, 10.0) if m * scale >= raw)


def snapshot_times(start: float, end: float, every: float) -> list[float]:
    """``start, start + every, ...`` up to ``end``, and ``end`` itself when the last instant
    falls more than half a period before it.

    Raises:
        PlotError: ``every`` not > 0, or more than :data:`MAX_SNAPSHOTS` snapshots.
    """
    if not (math.isfinite(every) and every > 0.0):
        raise PlotError(f"--every must be a positive number of seconds, got {every:g}")
    count = math.floor((end - start) / every + 1e-9) + 1
    if count > MAX_SNAPSHOTS:
        raise PlotError(f"--every {every:g} s gives {count} snapshots over "
                        f"{end - start:.1f} s; at most {MAX_SNAPSHOTS} (choose at least "
                        f"{(end - start) / (MAX_SNAPSHOTS - 1):.2f} s)")
    times = [start + k * every for k in range(max(count, 1))]
    if end - times[-1] > every / 2.0:
        times.append(end)
    return times


def decode_messages(source: BagSource, topics: Sequence[str], first: Optional[float] = None,
            last: Optional[float] = None) -> Iterator[tuple[str, float, Any]]:
    """``(topic, log time [s], message)`` of ``topics`` in log-time order; a topic whose type
    cannot be imported is skipped."""
    classes: dict[str, Any] = {}
    for topic in topics:
        try:
            classes[topic] = message_class(source.topics[topic].type)
        except (SchemaError, ValueError, KeyError):
            continue
    if not classes:
        return
    first_ns = None if first is None else max(0, round(first * 1e9))
    last_ns = None if last is None else round(last * 1e9)
    try:
        for message in source.messages(list(classes), first_ns, last_ns):
            yield (message.topic, message.log_time * 1e-9,
                   deserialize_message(message.data, classes[message.topic]))
    except ReplayError as exc:
        raise PlotError(str(exc)) from exc


def read_run(path: str, every: Optional[float] = None) -> RunRecord:
    """The run recorded in ``path`` (a recording directory or an ``.mcap`` file), with sensor
    snapshots every ``every`` seconds of its ground truth (automatic when None).

    Raises:
        PlotError: not a readable recording, no ground truth, a bad ``every``.
    """
    try:
        source = open_recording(path)
    except ReplayError as exc:
        raise PlotError(str(exc)) from exc
    notes = [source.warning] if source.warning else []
    types = {name: topic.type for name, topic in source.topics.items()}
    if not source.topics.get(TRUTH_TOPIC) or source.topics[TRUTH_TOPIC].message_count == 0:
        raise PlotError(f"{path} has no {TRUTH_TOPIC} messages: hilare plot draws runs of the "
                        f"simulator, whose ground truth it needs (topics: "
                        f"{', '.join(sorted(types)) or 'none'})")
    odometry_topic = next((t for t in ODOMETRY_TOPICS if source.topics.get(t)
                           and source.topics[t].message_count), "")
    references = sorted(t for t, kind in types.items() if kind == REFERENCE_TYPE)
    controls = sorted(t for t, kind in types.items() if kind == CONTROL_TYPE)
    statuses = sorted(t for t, kind in types.items() if kind == STATUS_TYPE)
    whole = [TRUTH_TOPIC, *references, *controls, *statuses]
    if odometry_topic:
        whole.append(odometry_topic)
    if WORLD_TOPIC in types:
        whole.append(WORLD_TOPIC)

    truth_t: list[float] = []
    truth_p: list[tuple[float, float, float]] = []
    collisions: list[tuple[float, float]] = []
    min_clearance = math.inf
    odo_t: list[float] = []
    odo_p: list[tuple[float, float, float]] = []
    ref_points: dict[str, list[tuple[float, float]]] = {t: [] for t in references}
    world: list[MarkerSpec] = []
    timeline = _Timeline()
    for topic, log_time, msg in decode_messages(source, whole):
        if topic == TRUTH_TOPIC:
            stamp = header_seconds(msg)
            pose = planar_pose(msg)
            if not pose.is_finite:
                continue
            truth_t.append(stamp)
            truth_p.append((pose.x, pose.y, pose.theta))
            min_clearance = min(min_clearance, float(msg.clearance))
            if msg.collision:
                collisions.append((pose.x, pose.y))
        elif topic == odometry_topic:
            pose = planar_pose(msg) if hasattr(msg, "theta") else odometry_pose(msg)
            if pose.is_finite:
                odo_t.append(header_seconds(msg))
                odo_p.append((pose.x, pose.y, pose.theta))
        elif topic in ref_points:
            if msg.pose_valid and math.isfinite(msg.x) and math.isfinite(msg.y):
                ref_points[topic].append((float(msg.x), float(msg.y)))
        elif topic == WORLD_TOPIC:
            world = specs_from_array(msg)  # the latest one (a moving world: its last state)
        elif topic in controls:
            timeline.control(log_time, msg)
        else:
            timeline.status(topic, log_time, msg)
    truth = PoseTrack.from_samples(truth_t, np.array(truth_p).reshape(-1, 3))
    start, end = float(truth.times[0]), float(truth.times[-1])
    instants = snapshot_times(start, end, every if every is not None else
                              nice_period(end - start))
    snapshots = [_snapshot(source, types, t) for t in instants]
    return RunRecord(
        path=path, start=start, end=end, truth=truth,
        collisions=np.array(collisions, dtype=np.float64).reshape(-1, 2),
        min_clearance=min_clearance,
        odometry=PoseTrack.from_samples(odo_t, np.array(odo_p).reshape(-1, 3)),
        odometry_topic=odometry_topic,
        references={t: np.array(p, dtype=np.float64).reshape(-1, 2)
                    for t, p in ref_points.items()},
        world_markers=world, snapshots=snapshots, activities=timeline.finish(end),
        requests=timeline.requests, topics=types, notes=notes)


def _snapshot(source: BagSource, types: dict[str, str], t: float) -> Snapshot:
    """The latest sensor samples dated at most :data:`LOOKBACK` before ``t``."""
    snap = Snapshot(time=t)
    wanted = [topic for topic in (SCAN_TOPIC, SONAR_TOPIC, *SEGMENT_TOPICS.values(),
                                  FORCE_TOPIC, BAND_TOPIC) if topic in types]
    sonar: dict[int, RangeSample] = {}
    for topic, log_time, msg in decode_messages(source, wanted, t - LOOKBACK, t + 1e-6):
        if topic == SCAN_TOPIC:
            snap.scan = scan_sample(msg)
        elif topic == SONAR_TOPIC:
            reading = range_sample(msg)
            if reading is not None and reading.stamp >= t - SONAR_WINDOW:
                sonar[reading.sensor] = reading
        elif topic == FORCE_TOPIC:
            snap.force = force_sample(msg, log_time) or snap.force
        elif topic == BAND_TOPIC:
            snap.band = band_sample(msg, log_time) or snap.band
        else:
            source_name = next(k for k, v in SEGMENT_TOPICS.items() if v == topic)
            snap.segments[source_name] = segments_sample(msg)
    snap.sonar = sorted(sonar.values(), key=lambda r: r.sensor)
    return snap


class _Timeline:
    """Activities and requests from the control posters, outcomes from action status."""

    def __init__(self) -> None:
        self.running: dict[tuple[str, int], ActivityBar] = {}
        self.done: list[ActivityBar] = []
        self.requests: list[RequestMark] = []
        self.counters: dict[str, tuple[int, int]] = {}
        self.finals: list[tuple[str, str, float, str]] = []  # module, request, time, status
        self._seen_goals: set[tuple[str, bytes]] = set()

    def control(self, log_time: float, msg: Any) -> None:
        module = str(msg.module)
        stamp = header_seconds(msg) or log_time
        present = {int(a.id): a for a in msg.activities}
        new = 0
        for activity_id, activity in present.items():
            key = (module, activity_id)
            bar = self.running.get(key)
            if bar is None:
                started = time_seconds(activity.started)
                self.running[key] = ActivityBar(module, str(activity.request), activity_id,
                                                started if started > 0.0 else stamp, None,
                                                "running")
                new += 1
            elif activity.report.name and activity.report.name != "OK":
                bar.outcome = str(activity.report.name)
        for key in [k for k in self.running if k[0] == module and k[1] not in present]:
            bar = self.running.pop(key)
            bar.end = stamp
            self.done.append(bar)
        received, rejected = int(msg.requests_received), int(msg.requests_rejected)
        before = self.counters.get(module, (0, 0))
        self.counters[module] = (received, rejected)
        without_activity = received - before[0] - new
        if without_activity > 0:
            self.requests.append(RequestMark(module, stamp, without_activity,
                                             str(msg.last_report.name),
                                             rejected > before[1]))

    def status(self, topic: str, log_time: float, msg: Any) -> None:
        parts = topic.strip("/").split("/")
        if len(parts) < 4 or parts[-2:] != ["_action", "status"]:
            return
        module, request = parts[0], parts[1]
        for status in msg.status_list:
            name = TERMINAL_STATUS.get(int(status.status))
            goal = (topic, bytes(status.goal_info.goal_id.uuid))
            if name is None or goal in self._seen_goals:
                continue
            self._seen_goals.add(goal)
            self.finals.append((module, request, log_time, name))

    def finish(self, end: float) -> list[ActivityBar]:
        """Every activity, each with the final action status nearest its end."""
        bars = self.done + list(self.running.values())
        for bar in bars:
            if bar.end is None:
                continue
            match = [(abs(t - bar.end), status) for m, r, t, status in self.finals
                     if m == bar.module and r == bar.request
                     and abs(t - bar.end) <= STATUS_MATCH]
            if match:
                bar.outcome = min(match)[1]
            elif bar.outcome == "running":
                bar.outcome = "ended"
        return sorted(bars, key=lambda b: (b.module, b.start))


#!/usr/bin/env python3
"""Benchmark the recorder (``hilare.recording.recorder.Recorder``): throughput against the raw
``mcap`` writer, end to end over DDS, and drops at 1× and 5× the full suite's traffic.

Method (one run, side by side, everything on a private ``ROS_DOMAIN_ID`` with localhost-only
discovery):

1. **isolation**: the same ``--messages`` serialized messages (one cycle = one 361-beam
   ``sensor_msgs/LaserScan``, 32 ``sensor_msgs/Range``, one ``hilare_msgs/UsEchos`` and one
   ``hilare_msgs/Reference``, each serialized once with ``rclpy.serialization``) written (a) by
   the raw ``mcap.writer.Writer`` (the floor: ``add_message`` with ``time.time_ns()`` as log
   and publish time) and (b) by the recorder's per-message callback ``Recorder._on_message``
   fed the bytes directly (what a raw subscription hands it), for each compression (none,
   zstd, lz4), same chunk size (1 MiB), to a file in a temporary directory, ``finish``/``close``
   included. Raw and recorder runs alternate, ``--repeats`` times; the best run of each is
   kept (the least disturbed by the shared machine), the median is reported too. Target:
   recorder ≥ 0.8× raw in messages/s.
2. **end to end**: a publisher in a child process publishes the same mix (reliable, volatile,
   keep-last 1000) as fast as it can for ``--flood-seconds`` (once per compression), and at
   fixed total rates (``--e2e-rates``, zstd); the Recorder in this process (a
   ``SingleThreadedExecutor`` spinning its raw subscriptions, the QoS it chooses) records
   it. Published (the child's count, all acknowledged or timed out) vs recorded (the
   recorder's count), delivered messages/s, ratio to the raw writer's messages/s.
3. **suite traffic**: the full suite's nominal traffic (:data:`SUITE`: every module running at
   once, its period from the configs; see the JSON's ``suite_mix``) published from a child
   process with each topic's own QoS (posters: reliable, transient-local, keep-last 1; streams
   keep-last 10; sonar keep-all), on a schedule without drift where a late tick fires once and
   the periods it missed are skipped and counted (as an rclpy timer does; a catch-up burst
   would make keep-last-1 poster writers overwrite their own samples), so the effective rate
   (published messages/s over nominal) is reported too, at 1× for ``--nominal-seconds``
   and at ``--soak-factor``× for ``--soak-seconds`` (the official run: 5.5× asked, for an
   effective rate of at least 5×, for 600 s). The
   Recorder (zstd, the default) chooses its QoS from the offers. Per topic: published vs
   recorded, the latter counted by reading the MCAP back with ``mcap.reader``; the recorder
   process's CPU (``time.process_time`` over the wall time between its first and last message)
   in total and per 10-s interval, and its peak RSS. Target: zero drops.

4. **stall test** (``--stall-test``, run alone, not part of the default run): the suite's
   traffic at ``--stall-factor``× for ``--stall-seconds`` (5× for 30 s) from a publisher
   process, recorded by a recorder process (``--stall-recorder``, the same ``record_child``)
   that this process freezes with SIGSTOP ... SIGCONT for each of ``--stalls`` seconds (0.3 and
   1), evenly spaced; the missing publication indices read back are attributed to the stall
   around them (``STALL_BEFORE_S`` before it to ``STALL_AFTER_S`` after) and split by the
   publisher's QoS. Each of ``--stall-variants`` loads the Fast DDS profile
   ``hilare/genom/fastdds_shm.xml`` (a larger shared-memory port queue and segment) in no
   process, the recorder's, the publisher's or both, ``--stall-repeats`` times, interleaved.

Prints JSON (``--json`` writes it too) with the machine, the commit, the load average at start
and end; ``--markdown`` writes a rendering.

Usage::

    scripts/run.sh python scripts/bench_recorder.py [--quick] [--json OUT] [--markdown OUT]
    scripts/run.sh python scripts/bench_recorder.py --stall-test --stall-variants \
        none,recorder,publisher,both --stall-repeats 2 [--json OUT] [--markdown OUT]
"""

from __future__ import annotations

import argparse
import contextlib
import heapq
import json
import math
import os
import resource
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, Optional

from bench_common import (
    fmt,
    isolated_env,
    machine_info,
    markdown_table,
    ratio,
    tail,
    write_json_atomic,
)

REPO = Path(__file__).resolve().parent.parent
DOMAIN_ID = 77
COMPRESSIONS = ("none", "zstd", "lz4")
CHUNK_SIZE = 1 << 20  # the Recorder's default
TARGET_RATIO = 0.8
SCAN_BEAMS = 361
SONARS = 32
E2E_DEPTH = 1000
MATCH_TIMEOUT_S = 30.0
ACK_TIMEOUT_S = 15.0
IDLE_END_S = 2.0
"""After the publisher has exited, the recorder spins until no message came for this long."""
CPU_INTERVAL_S = 10.0
MB = 1e6


# --- the messages -------------------------------------------------------------------------------
def _stamp(msg: Any, i: int = 0) -> Any:
    msg.header.stamp.sec = 1000 + i
    msg.header.stamp.nanosec = 123_456_789
    return msg


def _robot_position() -> Any:
    from hilare_msgs.msg import RobotPosition

    msg = _stamp(RobotPosition())
    msg.header.frame_id = "odom"
    msg.x, msg.y, msg.theta, msg.v, msg.w = 3.2, 1.7, 0.4, 0.3, 0.05
    return msg


def _scan() -> Any:
    from sensor_msgs.msg import LaserScan

    msg = _stamp(LaserScan())
    msg.header.frame_id = "laser"
    msg.angle_min, msg.angle_max = -1.5708, 1.5708
    msg.angle_increment = 3.1416 / (SCAN_BEAMS - 1)
    msg.scan_time, msg.range_min, msg.range_max = 0.1, 0.05, 8.0
    msg.ranges = [0.5 + (i * 37 % 751) / 100.0 for i in range(SCAN_BEAMS)]
    return msg


def _range() -> Any:
    from sensor_msgs.msg import Range

    msg = _stamp(Range())
    msg.header.frame_id = "sonar_7"
    msg.radiation_type = Range.ULTRASOUND
    msg.field_of_view, msg.min_range, msg.max_range, msg.range = 0.44, 0.1, 4.0, 1.83
    return msg


def _echos() -> Any:
    from hilare_msgs.msg import UsEchos

    msg = _stamp(UsEchos())
    msg.header.frame_id = "base_link"
    msg.ranges = [1.0 + 0.1 * i for i in range(SONARS)]
    msg.valid = [True] * SONARS
    msg.fired = [True] * SONARS
    for name in ("sensor_x", "sensor_y", "sensor_theta", "point_x", "point_y"):
        setattr(msg, name, [0.01 * i for i in range(SONARS)])
    msg.range_min, msg.range_max, msg.cone_half_angle = 0.1, 4.0, 0.22
    msg.robot = _robot_position()
    return msg


def _reference() -> Any:
    from hilare_msgs.msg import Reference

    msg = _stamp(Reference())
    msg.header.frame_id = "odom"
    msg.x, msg.y, msg.theta, msg.v, msg.w, msg.pose_valid = 3.2, 1.7, 0.4, 0.3, 0.05, True
    return msg


def _segments(n: int) -> Callable[[], Any]:
    def make() -> Any:
        from hilare_msgs.msg import Segment2D, Segments

        msg = _stamp(Segments())
        msg.header.frame_id = "base_link"
        msg.robot = _robot_position()
        msg.segments = [Segment2D(x1=0.1 * i, y1=1.0, x2=0.1 * i + 0.5, y2=1.2, distance=1.0,
                                  label="") for i in range(n)]
        msg.point_x, msg.point_y = [0.5, 0.7], [1.1, -0.9]
        return msg
    return make


def _clock() -> Any:
    from rosgraph_msgs.msg import Clock

    msg = Clock()
    msg.clock.sec, msg.clock.nanosec = 1000, 10_000_000
    return msg


def _odom() -> Any:
    from nav_msgs.msg import Odometry

    msg = _stamp(Odometry())
    msg.header.frame_id, msg.child_frame_id = "odom", "base_link"
    msg.pose.pose.position.x, msg.pose.pose.position.y = 3.2, 1.7
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = 0.2, 0.98
    msg.twist.twist.linear.x = 0.3
    return msg


def _truth() -> Any:
    from hilare_msgs.msg import SimTruth

    msg = _stamp(SimTruth())
    msg.header.frame_id = "map"
    msg.x, msg.y, msg.theta, msg.clearance = 3.2, 1.7, 0.4, 0.9
    return msg


def _twist() -> Any:
    from geometry_msgs.msg import Twist

    msg = Twist()
    msg.linear.x, msg.angular.z = 0.3, 0.05
    return msg


def _plain(type_name: str, strings: Optional[dict[str, str]] = None) -> Callable[[], Any]:
    def make() -> Any:
        from hilare.recording.recorder import message_class

        msg = message_class(type_name)()
        if hasattr(msg, "header"):
            _stamp(msg)
            msg.header.frame_id = "odom"
        for name, value in (strings or {}).items():
            setattr(msg, name, value)
        return msg
    return make


def _control(module: str) -> Callable[[], Any]:
    def make() -> Any:
        from hilare_msgs.msg import ControlPoster, TaskInfo

        msg = _stamp(ControlPoster())
        msg.module = module
        msg.tasks = [TaskInfo(name="main", period=0.05, last_duration=0.0004, steps=12345)]
        return msg
    return make


def _band_state() -> Any:
    from hilare_msgs.msg import BandBubble, BandState

    msg = _stamp(BandState())
    msg.request, msg.state, msg.controller_state, msg.metric = (
        "run", "CONVERGED", "COMMITTED", "diff_drive")
    msg.bubbles = [BandBubble(x=0.2 * i, y=3.0, theta=0.0, radius=0.6) for i in range(50)]
    return msg


def _path() -> Any:
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg

    msg = _stamp(PathMsg())
    msg.header.frame_id = "odom"
    msg.poses = [_stamp(PoseStamped()) for _ in range(50)]
    return msg


def _markers() -> Any:
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray

    markers = []
    for i, count in enumerate((120, 40, 32, 12)):  # trail, laser points, cones, segments
        marker = Marker()
        marker.header.frame_id = "map"
        marker.ns, marker.id, marker.type = f"robot_{i}", i, Marker.LINE_STRIP
        marker.points = [Point(x=0.01 * k, y=0.02 * k) for k in range(count)]
        markers.append(marker)
    return MarkerArray(markers=markers)


PAYLOADS: dict[str, Callable[[], Any]] = {
    "scan": _scan, "range": _range, "us_echos": _echos, "reference": _reference,
    "robot_position": _robot_position, "clock": _clock, "odom": _odom, "truth": _truth,
    "twist": _twist, "segments_us": _segments(2), "segments_laser": _segments(4),
    "segments_avoid": _segments(3), "band_state": _band_state, "path": _path,
    "markers": _markers,
    "avoid_force": _plain("hilare_msgs/msg/AvoidForce"),
    "avoid_state": _plain("hilare_msgs/msg/AvoidState",
                          {"request": "track", "state": "AVOIDANCE", "mode": "rotational"}),
    "sbc_state": _plain("hilare_msgs/msg/SbcState",
                        {"request": "plan", "plan_status": "RUNNING",
                         "action": "SBC_WALL_FOLLOW", "task": "control", "phase": "FOLLOW"}),
    "loco_feedback": _plain("hilare_msgs/action/LocoTrack_FeedbackMessage"),
    "avoid_feedback": _plain("hilare_msgs/action/AvoidTrack_FeedbackMessage"),
    "pilo_feedback": _plain("hilare_msgs/action/PiloExecute_FeedbackMessage"),
}
for _module in ("loco", "us", "us_vir", "laser", "avoid", "pilo", "sbc", "band"):
    PAYLOADS[f"control_{_module}"] = _control(_module)


@dataclass(frozen=True)
class Stream:
    """One topic of a traffic mix: ``burst`` messages every ``1 / hz`` seconds."""

    topic: str
    type: str
    hz: float
    burst: int
    qos: str  # poster | stream | sonar | depth10 | e2e
    payload: str
    source: str

    @property
    def per_s(self) -> float:
        return self.hz * self.burst


def _posters(module: str, rows: Sequence[tuple[str, str, str]], hz: float,
             source: str) -> list[Stream]:
    return [Stream(f"/{module}/{name}", type_name, hz, 1, "poster", payload, source)
            for name, type_name, payload in rows]


REF = "hilare_msgs/msg/Reference"
SEGS = "hilare_msgs/msg/Segments"
SUITE: list[Stream] = [
    Stream("/clock", "rosgraph_msgs/msg/Clock", 100.0, 1, "depth10", "clock",
           "hilare_sim: one per physics step (step 0.01 s)"),
    Stream("/scan", "sensor_msgs/msg/LaserScan", 10.0, 1, "stream", "scan",
           "hilare_sim laser_period 0.1 s, 361 beams"),
    Stream("/sonar", "sensor_msgs/msg/Range", 20.0, SONARS, "sonar", "range",
           "hilare_sim sonar_period 0.05 s, 32 sonars fired together (SIMULT)"),
    Stream("/odom", "nav_msgs/msg/Odometry", 50.0, 1, "stream", "odom",
           "hilare_sim odom_period 0.02 s"),
    Stream("/sim/truth", "hilare_msgs/msg/SimTruth", 20.0, 1, "stream", "truth",
           "hilare_sim truth_period 0.05 s"),
    Stream("/cmd_vel", "geometry_msgs/msg/Twist", 40.0, 1, "depth10", "twist",
           "Loco period 0.025 s"),
    *_posters("loco", [("position", "hilare_msgs/msg/RobotPosition", "robot_position")],
              40.0, "Loco period 0.025 s"),
    Stream("/loco/track/_action/feedback", "hilare_msgs/action/LocoTrack_FeedbackMessage",
           40.0, 1, "depth10", "loco_feedback", "Loco track, one feedback per period"),
    *_posters("us", [("echos", "hilare_msgs/msg/UsEchos", "us_echos"),
                     ("segments", SEGS, "segments_us")], 20.0, "US period 0.05 s"),
    *_posters("us_vir", [("echos", "hilare_msgs/msg/UsEchos", "us_echos")], 20.0,
              "US_VIR period 0.05 s (laser_rays off: no /us_vir/scan)"),
    *_posters("laser", [("segments", SEGS, "segments_laser")], 20.0, "Laser period 0.05 s"),
    *_posters("avoid", [("ref", REF, "reference"), ("segments", SEGS, "segments_avoid"),
                        ("force", "hilare_msgs/msg/AvoidForce", "avoid_force"),
                        ("state", "hilare_msgs/msg/AvoidState", "avoid_state")],
              20.0, "Avoid period 0.05 s"),
    Stream("/avoid/track/_action/feedback", "hilare_msgs/action/AvoidTrack_FeedbackMessage",
           20.0, 1, "depth10", "avoid_feedback", "Avoid track, one feedback per period"),
    *_posters("pilo", [("ref", REF, "reference")], 20.0, "Pilo period 0.05 s"),
    Stream("/pilo/execute/_action/feedback",
           "hilare_msgs/action/PiloExecute_FeedbackMessage", 20.0, 1, "depth10",
           "pilo_feedback", "Pilo execute, one feedback per period"),
    *_posters("sbc", [("ref", REF, "reference"),
                      ("state", "hilare_msgs/msg/SbcState", "sbc_state")], 20.0,
              "SBC period 0.05 s"),
    *_posters("band", [("ref", REF, "reference"),
                       ("state", "hilare_msgs/msg/BandState", "band_state")], 20.0,
              "Band period 0.05 s, 50 bubbles"),
    *_posters("band", [("path", "nav_msgs/msg/Path", "path")], 2.0,
              "Band path_period 0.5 s, 50 poses"),
    Stream("/viz/robot", "visualization_msgs/msg/MarkerArray", 5.0, 1, "stream", "markers",
           "viz rate 5 Hz"),
    *[Stream(f"/{m}/control", "hilare_msgs/msg/ControlPoster", 1.0, 1, "poster",
             f"control_{m}", "control_poster_period 1.0 s (unsolicited)")
      for m in ("loco", "us", "us_vir", "laser", "avoid", "pilo", "sbc", "band")],
]
"""The full suite's nominal traffic: the simulator, Loco, US, US_VIR, Laser, Avoid, Pilo, SBC,
Band and the viz node all running at once (in a real run only one of Pilo, SBC and Band
drives Loco, so this is an upper bound). Periods from hilare_sim/config/hilare_sim.yaml,
hilare_sim/core.py (odom, truth), the module configs and the viz node's default rate."""

MIX_CYCLE: list[tuple[str, str, str, int]] = [
    ("/bench/scan", "sensor_msgs/msg/LaserScan", "scan", 1),
    ("/bench/sonar", "sensor_msgs/msg/Range", "range", SONARS),
    ("/bench/echos", "hilare_msgs/msg/UsEchos", "us_echos", 1),
    ("/bench/ref", REF, "reference", 1),
]
"""The throughput mix, one cycle: topic, type, payload, messages per cycle."""
CYCLE_LEN = sum(n for *_, n in MIX_CYCLE)


SEQ_OFFSET = 4
"""Where a serialized message with a header (or a ``Clock``) has its stamp's seconds, after the
4-byte CDR encapsulation: the publisher writes its per-topic publication index there, so that
the read-back finds which messages are missing and when."""
LAG_EVENT_S = 0.1
STALL_EVENT_S = 0.1
CLUSTER_S = 1.0


def sequenced(payload: str) -> bool:
    """Whether a payload carries the publication index (it starts with a header or a time)."""
    msg = PAYLOADS[payload]()
    return hasattr(msg, "header") or type(msg).__name__ == "Clock"


def payload_bytes(name: str) -> bytes:
    from rclpy.serialization import serialize_message

    return bytes(serialize_message(PAYLOADS[name]()))


def mix_messages(n: int) -> list[tuple[int, bytes]]:
    """``n`` messages of :data:`MIX_CYCLE` as (index in MIX_CYCLE, serialized bytes)."""
    data = [payload_bytes(payload) for _, _, payload, _ in MIX_CYCLE]
    cycle = [(i, data[i]) for i, (*_, count) in enumerate(MIX_CYCLE) for _ in range(count)]
    return [cycle[k % len(cycle)] for k in range(n)]


def qos_of(kind: str) -> Any:
    from rclpy.qos import QoSProfile

    from hilare.genom.poster import POSTER_QOS, STREAM_QOS
    from hilare_sim.node import SONAR_QOS

    return {"poster": POSTER_QOS, "stream": STREAM_QOS, "sonar": SONAR_QOS,
            "depth10": QoSProfile(depth=10), "e2e": QoSProfile(depth=E2E_DEPTH)}[kind]


# --- 1. isolation -------------------------------------------------------------------------------
def _channel_metadata() -> dict[str, str]:
    return {"offered_qos_profiles": "", "topic_type_hash": ""}


def write_raw(path: Path, messages: list[tuple[int, bytes]], compression: str) -> float:
    """The floor: the raw mcap writer. Returns the seconds taken (finish included)."""
    from mcap.writer import Writer

    from hilare.recording.recorder import COMPRESSIONS as KINDS
    from hilare.recording.schema import SCHEMA_ENCODING, message_definition

    with path.open("wb") as stream:
        writer = Writer(stream, chunk_size=CHUNK_SIZE, compression=KINDS[compression])
        writer.start(profile="ros2", library="bench-raw")
        channels = []
        for topic, type_name, _, _ in MIX_CYCLE:
            schema = writer.register_schema(name=type_name, encoding=SCHEMA_ENCODING,
                                            data=message_definition(type_name).encode())
            channels.append(writer.register_channel(topic=topic, message_encoding="cdr",
                                                    schema_id=schema,
                                                    metadata=_channel_metadata()))
        add, now = writer.add_message, time.time_ns
        began = time.perf_counter()
        for seq, (index, data) in enumerate(messages):
            stamp = now()
            add(channel_id=channels[index], log_time=stamp, data=data, publish_time=stamp,
                sequence=seq)
        writer.finish()
        return time.perf_counter() - began


def write_recorder(directory: Path, messages: list[tuple[int, bytes]], compression: str,
                   node: Any) -> float:
    """The recorder's write path: ``Recorder._on_message`` fed the bytes (no DDS)."""
    from hilare.recording.recorder import Recorder, TopicRecord

    recorder = Recorder(node, str(directory), topics=[], compression=compression,
                        chunk_size=CHUNK_SIZE)
    records = []
    for topic, type_name, _, _ in MIX_CYCLE:
        channel = recorder.writer.register_channel(
            topic=topic, message_encoding="cdr", schema_id=recorder._schema_id(type_name),
            metadata=_channel_metadata())
        record = TopicRecord(topic, type_name, channel, [], "")
        recorder.topics[topic] = record
        records.append(record)
    on_message = recorder._on_message
    began = time.perf_counter()
    for index, data in messages:
        on_message(records[index], data)
    recorder.close()
    return time.perf_counter() - began


def bench_isolation(workdir: Path, n: int, repeats: int) -> dict[str, Any]:
    import rclpy

    messages = mix_messages(n)
    payload = sum(len(d) for _, d in messages)
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bench_recorder_isolation", context=context)
    cases: dict[str, Any] = {}
    try:
        for compression in COMPRESSIONS:
            raw_s: list[float] = []
            rec_s: list[float] = []
            sizes: dict[str, int] = {}
            for rep in range(repeats):
                raw_path = workdir / f"raw_{compression}_{rep}.mcap"
                raw_s.append(write_raw(raw_path, messages, compression))
                sizes["raw"] = raw_path.stat().st_size
                raw_path.unlink()
                bag = workdir / f"rec_{compression}_{rep}"
                rec_s.append(write_recorder(bag, messages, compression, node))
                mcap_file = next(bag.glob("*.mcap"))
                sizes["recorder"] = mcap_file.stat().st_size
                mcap_file.unlink()
            cases[compression] = {
                "raw": _throughput(n, payload, raw_s, sizes["raw"]),
                "recorder": _throughput(n, payload, rec_s, sizes["recorder"]),
            }
            best = cases[compression]
            best["ratio_best"] = ratio(best["recorder"]["msg_per_s"], best["raw"]["msg_per_s"])
            best["ratio_median"] = ratio(best["recorder"]["msg_per_s_median"],
                                         best["raw"]["msg_per_s_median"])
            best["us_per_msg_overhead"] = (
                (min(rec_s) - min(raw_s)) / n * 1e6)
            print(json.dumps({"isolation": compression, **best}), file=sys.stderr)
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)
    return {"messages": n, "payload_bytes": payload, "repeats": repeats,
            "mix": [{"topic": t, "type": ty, "per_cycle": c, "bytes": len(payload_bytes(p))}
                    for t, ty, p, c in MIX_CYCLE],
            "chunk_size": CHUNK_SIZE, "cases": cases}


def _throughput(n: int, payload: int, seconds: list[float], size: int) -> dict[str, Any]:
    best, median = min(seconds), statistics.median(seconds)
    return {"seconds": seconds, "msg_per_s": n / best, "mb_per_s": payload / best / MB,
            "msg_per_s_median": n / median, "mb_per_s_median": payload / median / MB,
            "file_bytes": size, "us_per_msg": best / n * 1e6}


# --- the publisher child ------------------------------------------------------------------------
def publisher_main(spec_path: Path, out_path: Path) -> int:
    """Child process: publish a mix (schedule or flood) once the recorder has matched."""
    import rclpy
    from rclpy.duration import Duration

    from hilare.recording.recorder import message_class

    spec = json.loads(spec_path.read_text())
    streams = [Stream(**s) for s in spec["streams"]]
    rclpy.init()
    node = rclpy.create_node("bench_recorder_publisher")
    pubs = [node.create_publisher(message_class(s.type), s.topic, qos_of(s.qos))
            for s in streams]
    data = [payload_bytes(s.payload) for s in streams]
    stamped = [sequenced(s.payload) for s in streams]
    deadline = time.monotonic() + MATCH_TIMEOUT_S
    while any(p.get_subscription_count() < 1 for p in pubs):
        if time.monotonic() > deadline:
            missing = [s.topic for s, p in zip(streams, pubs, strict=True)
                       if p.get_subscription_count() < 1]
            out_path.write_text(json.dumps({"error": f"no subscriber on {missing}"}))
            return 2
        time.sleep(0.05)
    time.sleep(0.2)  # let the last matches settle on both sides
    counts = [0] * len(streams)
    skipped = [0] * len(streams)
    cpu0, began = time.process_time(), time.monotonic()
    max_lag = 0.0
    lag_by_s: dict[int, float] = {}  # whole seconds since the start -> the worst lag [s]
    if spec["mode"] == "flood":
        end = began + spec["seconds"]
        order = [i for i, s in enumerate(streams) for _ in range(s.burst)]
        publishers = [(pubs[i].publish, data[i], i) for i in order]
        while time.monotonic() < end:
            for publish, payload, i in publishers:
                publish(payload)
                counts[i] += 1
    else:
        factor = spec["factor"]
        end = began + spec["seconds"]
        heap = [(began, i) for i in range(len(streams))]
        heapq.heapify(heap)
        periods = [1.0 / (s.hz * factor) for s in streams]
        while True:
            due, i = heap[0]
            if due >= end:
                break
            now = time.monotonic()
            if due > now:
                time.sleep(due - now)
                continue
            max_lag = max(max_lag, now - due)
            if now - due > LAG_EVENT_S:
                second = int(now - began)
                lag_by_s[second] = max(lag_by_s.get(second, 0.0), now - due)
            # like an rclpy timer: a late tick fires once, the periods it missed are skipped
            # (counted), so that a descheduled publisher does not flush a burst of catch-up
            # messages no module would send
            missed = math.floor((now - due) / periods[i])
            skipped[i] += missed
            heapq.heapreplace(heap, (due + (missed + 1) * periods[i], i))
            publish, payload = pubs[i].publish, data[i]
            if stamped[i]:
                buffer = bytearray(payload)
                for _ in range(streams[i].burst):
                    struct.pack_into("<i", buffer, SEQ_OFFSET, counts[i])
                    publish(bytes(buffer))
                    counts[i] += 1
            else:
                for _ in range(streams[i].burst):
                    publish(payload)
                    counts[i] += 1
    wall = time.monotonic() - began
    cpu = time.process_time() - cpu0
    acked = [bool(p.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT_S))) for p in pubs]
    out_path.write_text(json.dumps({
        "published": {s.topic: c for s, c in zip(streams, counts, strict=True)},
        "all_acked": all(acked),
        "not_acked": [s.topic for s, a in zip(streams, acked, strict=True) if not a],
        "publish_seconds": wall, "cpu_percent": 100.0 * cpu / wall if wall > 0 else None,
        "max_schedule_lag_ms": max_lag * 1000.0,
        "skipped_ticks": {s.topic: k for s, k in zip(streams, skipped, strict=True) if k},
        "skipped_messages": sum(k * s.burst for s, k in zip(streams, skipped, strict=True)),
        "lag_events_t_s_ms": [[float(t), round(lag * 1000.0, 1)]
                              for t, lag in sorted(lag_by_s.items())],
        "sequenced_topics": [s.topic for s, st in zip(streams, stamped, strict=True) if st],
    }))
    node.destroy_node()
    rclpy.shutdown()
    return 0


# --- recording a child's traffic ----------------------------------------------------------------
def record_child(workdir: Path, name: str, spec: dict[str, Any], compression: str,
                 read_back: bool, publisher_env: Optional[dict[str, str]] = None,
                 on_first: Optional[Callable[[float], None]] = None) -> dict[str, Any]:
    """Start the publisher child with ``spec`` (environment ``publisher_env``, by default this
    process's), record its topics here, return the counts; ``on_first`` is called with the
    ``time.monotonic()`` of the first message recorded."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from hilare.recording.recorder import Recorder

    streams = [Stream(**s) for s in spec["streams"]]
    spec_path, out_path = workdir / f"{name}.spec.json", workdir / f"{name}.out.json"
    spec_path.write_text(json.dumps(spec))
    bag = workdir / name
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bench_recorder", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    recorder = Recorder(node, str(bag), topics=[s.topic for s in streams],
                        compression=compression, discovery_period=0.2)
    stderr = workdir / f"{name}.stderr"
    proc = subprocess.Popen(
        [sys.executable, __file__, "--publisher", str(spec_path), str(out_path)],
        env=os.environ.copy() if publisher_env is None else publisher_env,
        stdout=subprocess.DEVNULL, stderr=stderr.open("wb"),
        start_new_session=True)
    first: Optional[tuple[float, float]] = None
    last: tuple[float, float] = (0.0, 0.0)
    seen = 0
    series: list[dict[str, Any]] = []
    mark: Optional[tuple[float, float, int]] = None
    last_poll = time.monotonic()
    exited_at: Optional[float] = None
    stalls: list[list[float]] = []
    max_stall = 0.0
    previous = time.monotonic()
    try:
        while True:
            executor.spin_once(timeout_sec=0.05)
            count = recorder.message_count
            now = time.monotonic()
            gap = now - previous
            previous = now
            if first is not None and exited_at is None:
                max_stall = max(max_stall, gap)
                if gap > STALL_EVENT_S:
                    if stalls and int(now - first[0]) == stalls[-1][0]:
                        stalls[-1][1] = max(stalls[-1][1], round(gap * 1000.0, 1))
                    else:
                        stalls.append([float(int(now - first[0])), round(gap * 1000.0, 1)])
            if count != seen:
                seen = count
                last = (now, time.process_time())
                if first is None:
                    first = last
                    mark = (now, last[1], count)
                    if on_first is not None:
                        on_first(now)
            if mark is not None and now - mark[0] >= CPU_INTERVAL_S:
                cpu = time.process_time()
                series.append({"t_s": round(now - first[0], 1) if first else None,
                               "cpu_percent": 100.0 * (cpu - mark[1]) / (now - mark[0]),
                               "msg_per_s": (count - mark[2]) / (now - mark[0])})
                mark = (now, cpu, count)
            if now - last_poll > 0.1:
                last_poll = now
                if exited_at is None and proc.poll() is not None:
                    exited_at = now
                if exited_at is not None and now - max(exited_at, last[0]) > IDLE_END_S:
                    break
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        qos = {t: _qos_text(r.subscription.qos_profile) for t, r in recorder.topics.items()
               if r.subscription is not None}
        recorder.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=context)
    child: dict[str, Any] = json.loads(out_path.read_text()) if out_path.is_file() else {
        "error": f"publisher rc {proc.returncode}: {tail(stderr)}"}
    recorded = {t: r.count for t, r in recorder.topics.items()}
    result: dict[str, Any] = {
        "compression": compression, "publisher": child, "recorder_counts": recorded,
        "recorder_qos": qos, "mcap_bytes": next(bag.glob("*.mcap")).stat().st_size,
        "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0,
        "cpu_series": series,
        "recorder_max_loop_gap_ms": max_stall * 1000.0,
        "recorder_loop_gaps_t_s_ms": stalls,
    }
    if first is not None and last[0] > first[0]:
        wall = last[0] - first[0]
        result["record_seconds"] = wall
        result["recorder_cpu_percent"] = 100.0 * (last[1] - first[1]) / wall
        result["recorded_msg_per_s"] = (recorder.message_count - 1) / wall
    if read_back:
        began = time.monotonic()
        result["read_back"], result["gaps"] = read_counts(
            next(bag.glob("*.mcap")), set(child.get("sequenced_topics", [])))
        result["drop_clusters"] = clusters(result["gaps"])
        result["read_back_seconds"] = time.monotonic() - began
    with contextlib.suppress(StopIteration):
        next(bag.glob("*.mcap")).unlink()
    published = child.get("published", {})
    counted = result.get("read_back", recorded)
    result["topics"] = [{
        "topic": s.topic, "published": published.get(s.topic),
        "recorded": counted.get(s.topic, 0),
        "dropped": (published[s.topic] - counted.get(s.topic, 0)
                    if s.topic in published else None),
    } for s in streams]
    total_pub = sum(published.values()) if published else None
    total_rec = sum(counted.get(s.topic, 0) for s in streams)
    result["published_total"], result["recorded_total"] = total_pub, total_rec
    result["dropped_total"] = total_pub - total_rec if total_pub is not None else None
    return result


def _qos_text(qos: Any) -> str:
    return (f"{qos.reliability.name.lower()}, {qos.durability.name.lower()}, "
            f"{qos.history.name.lower()} {qos.depth}")


def read_counts(path: Path, stamped: set[str]) -> tuple[dict[str, int], list[list[Any]]]:
    """Messages per topic, read back from the MCAP file with ``mcap.reader``, and the gaps in
    the publication indices of the ``stamped`` topics: ``[t_s, topic, missing]`` with ``t_s``
    the log time of the message after the gap, from the first message of the file."""
    from mcap.reader import make_reader

    counts: Counter[str] = Counter()
    expected: dict[str, int] = {}
    gaps: list[list[Any]] = []
    t0: Optional[int] = None
    with path.open("rb") as stream:
        for _schema, channel, message in make_reader(stream).iter_messages(
                log_time_order=False):
            topic = channel.topic
            counts[topic] += 1
            t0 = message.log_time if t0 is None else t0
            if topic in stamped:
                index = struct.unpack_from("<i", message.data, SEQ_OFFSET)[0]
                missing = index - expected.get(topic, 0)
                if missing != 0:
                    gaps.append([round((message.log_time - t0) / 1e9, 3), topic, missing])
                expected[topic] = index + 1
    return dict(counts), gaps


def clusters(gaps: list[list[Any]]) -> list[dict[str, Any]]:
    """Gaps grouped into drop events (gaps less than ``CLUSTER_S`` apart)."""
    events: list[dict[str, Any]] = []
    for t, topic, missing in sorted(gaps):
        if events and t - events[-1]["t_end_s"] <= CLUSTER_S:
            event = events[-1]
        else:
            event = {"t_start_s": t, "t_end_s": t, "missing": 0, "topics": []}
            events.append(event)
        event["t_end_s"] = t
        event["missing"] += missing
        if topic not in event["topics"]:
            event["topics"].append(topic)
    for event in events:
        event["topics"] = len(event["topics"])
    return events


# --- 2. end to end ------------------------------------------------------------------------------
def e2e_streams(total_hz: Optional[float]) -> list[dict[str, Any]]:
    cycles = (total_hz or CYCLE_LEN) / CYCLE_LEN
    return [asdict(Stream(t, ty, cycles, n, "e2e", p, "throughput mix"))
            for t, ty, p, n in MIX_CYCLE]


def bench_e2e(workdir: Path, flood_s: float, rates: Sequence[float],
              isolation: dict[str, Any]) -> dict[str, Any]:
    cases = []
    runs: list[tuple[str, str, Optional[float]]] = [
        ("flood", c, None) for c in COMPRESSIONS]
    runs += [("rate", "zstd", r) for r in rates]
    for k, (mode, compression, rate) in enumerate(runs):
        spec = {"mode": mode, "seconds": flood_s, "factor": 1.0,
                "streams": e2e_streams(rate)}
        res = record_child(workdir, f"e2e_{k}", spec, compression, read_back=False)
        pub = res["publisher"]
        published = res["published_total"]
        raw = isolation.get("cases", {}).get(compression, {}).get("raw", {})
        row = {
            "mode": mode, "compression": compression, "target_msg_per_s": rate,
            "published": published, "recorded": res["recorded_total"],
            "dropped": res["dropped_total"],
            "published_msg_per_s": (published / pub["publish_seconds"]
                                    if published and pub.get("publish_seconds") else None),
            "recorded_msg_per_s": res.get("recorded_msg_per_s"),
            "recorder_cpu_percent": res.get("recorder_cpu_percent"),
            "publisher_cpu_percent": pub.get("cpu_percent"),
            "all_acked": pub.get("all_acked"), "error": pub.get("error"),
            "recorder_qos": sorted(set(res["recorder_qos"].values())),
            "topics": res["topics"],
        }
        row["ratio_to_raw"] = ratio(row["recorded_msg_per_s"], raw.get("msg_per_s"))
        payload = isolation.get("payload_bytes", 0) / max(1, isolation.get("messages", 1))
        row["recorded_mb_per_s"] = (row["recorded_msg_per_s"] * payload / MB
                                    if row["recorded_msg_per_s"] else None)
        print(json.dumps({"e2e": row}), file=sys.stderr)
        cases.append(row)
    return {"publisher_qos": f"reliable, volatile, keep_last {E2E_DEPTH}",
            "seconds": flood_s, "cases": cases}


# --- 3. suite traffic ---------------------------------------------------------------------------
def bench_suite(workdir: Path, factor: float, seconds: float, name: str) -> dict[str, Any]:
    spec = {"mode": "schedule", "seconds": seconds, "factor": factor,
            "streams": [asdict(s) for s in SUITE]}
    res = record_child(workdir, name, spec, "zstd", read_back=True)
    res["factor"], res["seconds"] = factor, seconds
    res["nominal_msg_per_s"] = factor * sum(s.per_s for s in SUITE)
    pub = res["publisher"]
    if res.get("published_total") and pub.get("publish_seconds"):
        res["published_msg_per_s"] = res["published_total"] / pub["publish_seconds"]
        res["effective_factor"] = res["published_msg_per_s"] / sum(s.per_s for s in SUITE)
    print(json.dumps({name: {k: res.get(k) for k in (
        "published_total", "recorded_total", "dropped_total", "recorder_cpu_percent")}}),
        file=sys.stderr)
    return res


def suite_table() -> list[dict[str, Any]]:
    return [{"topic": s.topic, "type": s.type, "msg_per_s": s.per_s, "qos": s.qos,
             "bytes": len(payload_bytes(s.payload)), "source": s.source} for s in SUITE]


# --- 4. stall test ------------------------------------------------------------------------------
STALL_VARIANTS = ("none", "recorder", "publisher", "both")
"""Where the recorder's Fast DDS profile (``FASTDDS_PROFILE``) is loaded: nowhere, in the
recorder's process, in the publisher's, in both."""
STALL_BEFORE_S = 0.5
STALL_AFTER_S = 3.0
"""A gap in a topic's publication indices read back at a log time from ``STALL_BEFORE_S``
before a stall began to ``STALL_AFTER_S`` after it ended is that stall's loss."""
FIRST_TIMEOUT_S = MATCH_TIMEOUT_S + 30.0


def _shm_mapped() -> dict[str, int]:
    """The Fast DDS shared-memory files this process maps, with their sizes (a listening port's
    size grows with its ``port_queue_capacity``, a segment's with its ``segment_size``)."""
    files: dict[str, int] = {}
    with open("/proc/self/maps") as maps:
        for line in maps:
            name = line.split()[-1] if line.split() else ""
            if name.startswith("/dev/shm/fastrtps_") and name not in files:
                with contextlib.suppress(OSError):
                    files[name.removeprefix("/dev/shm/")] = os.path.getsize(name)
    return files


def stall_recorder_main(spec_path: Path, out_path: Path) -> int:
    """Child process of the stall test: record the suite traffic (``record_child``, the
    publisher a grandchild, with or without the profile), write the result to ``out_path``;
    at the first message, write its ``time.monotonic()`` and this process's shared-memory files
    to ``out_path.with_suffix('.first')`` (the parent times its SIGSTOPs from it)."""
    from hilare.genom.transport import FASTDDS_PROFILES_ENV

    spec = json.loads(spec_path.read_text())
    env = os.environ.copy()
    if spec["publisher_profile"]:
        env[FASTDDS_PROFILES_ENV] = spec["profile"]
    else:
        env.pop(FASTDDS_PROFILES_ENV, None)
    first_path = out_path.with_suffix(".first")
    shm: dict[str, int] = {}

    def on_first(t: float) -> None:
        shm.update(_shm_mapped())
        write_json_atomic(first_path, {"t": t})

    res = record_child(spec_path.parent, spec["name"], spec["publisher_spec"], "zstd",
                       read_back=True, publisher_env=env, on_first=on_first)
    res["recorder_profile"] = os.environ.get(FASTDDS_PROFILES_ENV)
    res["recorder_shm_files"] = shm
    write_json_atomic(out_path, res)
    return 0


def _stall_losses(gaps: list[list[Any]], events: list[dict[str, Any]]) -> None:
    """Attribute each read-back gap to the stall around it (in place: ``events[i]['lost']``
    etc.); the rest go to an extra event ``outside``."""
    kinds = {s.topic: s.qos for s in SUITE}
    outside: dict[str, Any] = {"stall_s": None, "lost": 0, "topics": [], "by_qos": Counter(),
                               "gaps": []}
    for e in events:
        e.update(lost=0, topics=[], by_qos=Counter())
    for t, topic, missing in gaps:
        target = next((e for e in events
                       if e["t_start_s"] - STALL_BEFORE_S <= t <= e["t_end_s"] + STALL_AFTER_S),
                      outside)
        target["lost"] += missing
        if target is outside and len(outside["gaps"]) < 20:
            outside["gaps"].append([t, topic, missing])
        target["by_qos"][kinds.get(topic, "?")] += missing
        if topic not in target["topics"]:
            target["topics"].append(topic)
    for e in [*events, outside]:
        e["topics"], e["by_qos"] = len(e["topics"]), dict(e["by_qos"])
    events.append({"outside": True, **outside})


def stall_run(workdir: Path, variant: str, factor: float, seconds: float,
              stalls: Sequence[float], name: str) -> dict[str, Any]:
    """One run of the stall test: the suite at ``factor``× for ``seconds`` recorded by a child
    process that is frozen (SIGSTOP ... SIGCONT) for each of ``stalls`` seconds, evenly spaced."""
    import signal

    from hilare.genom.transport import FASTDDS_PROFILE, FASTDDS_PROFILES_ENV

    spec = {"name": name, "profile": str(FASTDDS_PROFILE),
            "publisher_profile": variant in ("publisher", "both"),
            "publisher_spec": {"mode": "schedule", "seconds": seconds, "factor": factor,
                               "streams": [asdict(s) for s in SUITE]}}
    spec_path, out_path = workdir / f"{name}.stall.json", workdir / f"{name}.result.json"
    spec_path.write_text(json.dumps(spec))
    env = os.environ.copy()
    if variant in ("none", "publisher"):
        env.pop(FASTDDS_PROFILES_ENV, None)
    else:
        env[FASTDDS_PROFILES_ENV] = str(FASTDDS_PROFILE)
    stderr = workdir / f"{name}.recorder.stderr"
    proc = subprocess.Popen(
        [sys.executable, __file__, "--stall-recorder", str(spec_path), str(out_path)],
        env=env, stdout=subprocess.DEVNULL, stderr=stderr.open("wb"), start_new_session=True)
    first_path = out_path.with_suffix(".first")
    events: list[dict[str, Any]] = []
    try:
        deadline = time.monotonic() + FIRST_TIMEOUT_S
        while not first_path.is_file():
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"stall run {name}: no message recorded: {tail(stderr)}")
            time.sleep(0.01)
        t_first = json.loads(first_path.read_text())["t"]
        for k, duration in enumerate(stalls):
            at = t_first + seconds * (k + 1) / (len(stalls) + 1)
            time.sleep(max(0.0, at - time.monotonic()))
            t0 = time.monotonic()
            os.kill(proc.pid, signal.SIGSTOP)
            time.sleep(duration)
            os.kill(proc.pid, signal.SIGCONT)
            t1 = time.monotonic()
            events.append({"stall_s": duration, "t_start_s": round(t0 - t_first, 3),
                           "t_end_s": round(t1 - t_first, 3)})
        proc.wait(timeout=seconds + 300.0)
    finally:
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGCONT)
            proc.kill()
            proc.wait()
    if not out_path.is_file():
        raise RuntimeError(f"stall run {name}: recorder rc {proc.returncode}: {tail(stderr)}")
    res = json.loads(out_path.read_text())
    _stall_losses(res.get("gaps", []), events)
    row = {"variant": variant, "name": name, "factor": factor, "seconds": seconds,
           "published": res["published_total"], "recorded": res["recorded_total"],
           "dropped": res["dropped_total"], "events": events,
           "recorder_profile": res.get("recorder_profile"),
           "publisher_profile": spec["publisher_profile"],
           "recorder_shm_files": res.get("recorder_shm_files"),
           "effective_factor": (res["published_total"] / res["publisher"]["publish_seconds"]
                                / sum(s.per_s for s in SUITE)
                                if res.get("published_total")
                                and res["publisher"].get("publish_seconds") else None),
           "publisher_max_lag_ms": res["publisher"].get("max_schedule_lag_ms"),
           "all_acked": res["publisher"].get("all_acked"),
           "recorder_maxrss_mb": res.get("maxrss_mb"),
           "recorder_qos": sorted(set(res.get("recorder_qos", {}).values())),
           "topics_with_drops": {t["topic"]: t["dropped"] for t in res["topics"]
                                 if t["dropped"]}}
    print(json.dumps({"stall": {k: row[k] for k in ("variant", "published", "dropped")},
                      "events": [(e.get("stall_s"), e["lost"]) for e in events]}),
          file=sys.stderr)
    return row


def bench_stall(workdir: Path, factor: float, seconds: float, stalls: Sequence[float],
                variants: Sequence[str], repeats: int) -> dict[str, Any]:
    """The stall test: each variant ``repeats`` times, interleaved."""
    runs = [stall_run(workdir, v, factor, seconds, stalls, f"stall_{v}_{r}")
            for r in range(repeats) for v in variants]
    return {"factor": factor, "seconds": seconds, "stalls_s": list(stalls),
            "variants": list(variants), "repeats": repeats, "runs": runs}


def render_stall(data: dict[str, Any]) -> list[str]:
    """The stall test as a Markdown table."""
    rows = []
    for run in data["runs"]:
        cells = [run["variant"], f"{run['effective_factor']:.2f}×"
                 if run.get("effective_factor") else "-", str(run["published"]),
                 str(run["dropped"])]
        for e in run["events"]:
            qos = ", ".join(f"{k} {v}" for k, v in sorted(e["by_qos"].items())) or "-"
            cells.append(f"{e['lost']} ({qos})")
        rows.append(cells)
    header = ["profile loaded in", "effective rate", "published", "dropped"]
    header += [f"lost at the {s:g}-s stall (by publisher QoS)" for s in data["stalls_s"]]
    header += ["lost outside the stalls"]
    return [f"**Stall test**: the suite at {data['factor']:g}× for {data['seconds']:g} s, "
            f"the recorder's process frozen (SIGSTOP, SIGCONT) for "
            f"{', '.join(f'{s:g}' for s in data['stalls_s'])} s, evenly spaced; "
            f"profile `{Path(data['runs'][0]['recorder_profile'] or 'fastdds_shm.xml').name}`"
            " loaded in no process (none), the recorder's (recorder), the publisher's "
            "(publisher), both (both):", "", markdown_table(header, rows)]


# --- Markdown -----------------------------------------------------------------------------------
def verdict_ratio(value: Optional[float]) -> str:
    if value is None:
        return "MISS (no data)"
    return "PASS" if value >= TARGET_RATIO else f"MISS ({value:.2f}×)"


def verdict_drops(run: dict[str, Any]) -> str:
    dropped = run.get("dropped_total")
    if dropped is None:
        return f"MISS (no data: {run.get('publisher', {}).get('error', '-')})"
    return "PASS" if dropped == 0 else f"MISS ({dropped} dropped)"


def render_markdown(data: dict[str, Any]) -> list[str]:
    """Tables of one result (used by bench_report.py's section 11 too)."""
    lines: list[str] = []
    if "fastdds_profile" in data:
        profile = data["fastdds_profile"]
        lines += [f"Fast DDS profile in the recorder's and the publishers' processes: "
                  f"{'`' + Path(profile).name + '`' if profile else 'none (defaults)'}.", ""]
    iso = data.get("isolation", {})
    rows = []
    for compression, case in iso.get("cases", {}).items():
        raw, rec = case.get("raw", {}), case.get("recorder", {})
        rows.append([compression, fmt(raw.get("msg_per_s"), ".0f"),
                     fmt(raw.get("mb_per_s"), ".1f"), fmt(rec.get("msg_per_s"), ".0f"),
                     fmt(rec.get("mb_per_s"), ".1f"), fmt(case.get("ratio_best")),
                     fmt(case.get("ratio_median")), fmt(case.get("us_per_msg_overhead")),
                     fmt(rec.get("file_bytes", 0) / MB, ".1f"),
                     f"≥ {TARGET_RATIO:g}×", verdict_ratio(case.get("ratio_best"))])
    if rows:
        lines += [f"**Throughput in isolation** ({fmt(iso.get('messages'))} messages, "
                  f"{fmt(iso.get('payload_bytes', 0) / MB, '.1f')} MB of CDR, best of "
                  f"{fmt(iso.get('repeats'))} alternating runs):", "",
                  markdown_table(["compression", "raw mcap msg/s", "raw MB/s",
                                  "recorder msg/s", "recorder MB/s", "ratio (best)",
                                  "ratio (median)", "recorder overhead µs/msg",
                                  "file MB", "target", "PASS/MISS"], rows), ""]
    e2e = data.get("e2e", {})
    rows = []
    for case in e2e.get("cases", []):
        rows.append([
            "as fast as it can" if case["mode"] == "flood"
            else f"{fmt(case.get('target_msg_per_s'), '.0f')} msg/s",
            case["compression"], fmt(case.get("published")), fmt(case.get("recorded")),
            fmt(case.get("dropped")), fmt(case.get("published_msg_per_s"), ".0f"),
            fmt(case.get("recorded_msg_per_s"), ".0f"), fmt(case.get("recorded_mb_per_s"), ".1f"),
            fmt(case.get("ratio_to_raw")) if case["mode"] == "flood" else "(rate-bound)",
            fmt(case.get("recorder_cpu_percent"), ".0f"),
            fmt(case.get("publisher_cpu_percent"), ".0f"),
        ])
    if rows:
        lines += [f"**End to end over DDS** (publisher child, {e2e.get('publisher_qos')}; "
                  f"{fmt(e2e.get('seconds'), '.0f')} s per case; the recorder's QoS: "
                  + "; ".join(sorted({q for c in e2e.get("cases", [])
                                     for q in c.get("recorder_qos", [])})) + "):", "",
                  markdown_table(["publisher", "compression", "published", "recorded",
                                  "dropped", "published msg/s", "recorded msg/s",
                                  "recorded MB/s", "ratio to raw mcap", "recorder CPU %",
                                  "publisher CPU %"], rows), ""]
    suite_rows = []
    for key in ("suite_1x", "suite_soak"):
        run = data.get(key)
        if not run:
            continue
        pub = run.get("publisher", {})
        suite_rows.append([
            f"{fmt(run.get('factor'), 'g')}×", fmt(run.get("seconds"), ".0f"),
            fmt(run.get("nominal_msg_per_s"), ".0f"), fmt(run.get("published_msg_per_s"), ".0f"),
            f"{fmt(run.get('effective_factor'))}×", fmt(run.get("published_total")),
            fmt(run.get("recorded_total")), fmt(run.get("dropped_total")),
            fmt(run.get("recorder_cpu_percent"), ".1f"),
            _cpu_range(run.get("cpu_series", [])), fmt(run.get("maxrss_mb"), ".0f"),
            fmt(pub.get("cpu_percent"), ".1f"), fmt(pub.get("max_schedule_lag_ms"), ".1f"),
            fmt(pub.get("skipped_messages")),
            fmt(run.get("mcap_bytes", 0) / MB, ".1f"), verdict_drops(run)])
    if suite_rows:
        lines += ["**Suite traffic** (recorded with zstd; counts read back from the MCAP):", "",
                  markdown_table(["rate", "s", "nominal msg/s", "published msg/s",
                                  "effective rate", "published", "recorded",
                                  "dropped", "recorder CPU %", "CPU % per 10 s (min-max)",
                                  "recorder peak RSS MB", "publisher CPU %",
                                  "publisher max lag ms",
                                  "publisher late ticks skipped (messages)", "MCAP MB",
                                  "PASS/MISS"],
                                 suite_rows), ""]
        lossy = [(key, t) for key in ("suite_1x", "suite_soak")
                 for t in data.get(key, {}).get("topics", []) if t.get("dropped")]
        if lossy:
            lines += ["Topics with drops: " + "; ".join(
                f"{key} {t['topic']} {t['dropped']} of {t['published']}"
                for key, t in lossy) + ".", ""]
        for key in ("suite_1x", "suite_soak"):
            run = data.get(key, {})
            if run:
                lines += [_events_text(key, run), ""]
        qos = data.get("suite_1x", {}).get("recorder_qos", {})
        if qos:
            lines += ["QoS the recorder chose: " + "; ".join(
                f"{q} ({n} topics)" for q, n in Counter(qos.values()).most_common()) + ".", ""]
    mix = data.get("suite_mix", [])
    if mix:
        lines += [f"Assumed nominal traffic ({len(mix)} topics, "
                  f"{sum(t['msg_per_s'] for t in mix):.0f} msg/s, "
                  f"{sum(t['msg_per_s'] * t['bytes'] for t in mix) / 1e3:.0f} kB/s of CDR):", "",
                  markdown_table(["topic", "type", "msg/s", "QoS", "bytes", "from"],
                                 [[f"`{t['topic']}`", t["type"], fmt(t["msg_per_s"], "g"),
                                   t["qos"], str(t["bytes"]), t["source"]] for t in mix]), ""]
    return lines


NEAR_S = 2.0


def _events_text(key: str, run: dict[str, Any]) -> str:
    """When the drops happened, with the publisher's late ticks and the recorder's stalls."""
    pub = run.get("publisher", {})
    lags = pub.get("lag_events_t_s_ms", [])
    stalls = run.get("recorder_loop_gaps_t_s_ms", [])
    drops = run.get("drop_clusters", [])

    def near(events: list[list[float]], t0: float, t1: float) -> str:
        hits = [e for e in events if t0 - NEAR_S <= e[0] <= t1 + NEAR_S]
        return (f"{len(hits)}, the longest {max(e[1] for e in hits):.0f} ms" if hits
                else "none")

    text = (f"{key}: seconds with a publisher tick more than {LAG_EVENT_S * 1000:.0f} ms "
            f"late: {len(lags)}"
            + (f" (the longest {max(e[1] for e in lags):.0f} ms)" if lags else "")
            + f"; seconds with a recorder loop gap over {STALL_EVENT_S * 1000:.0f} ms: "
            f"{len(stalls)}"
            + (f" (the longest {max(e[1] for e in stalls):.0f} ms)" if stalls else "")
            + f"; drop events (gaps in the publication indices of "
            f"{len(pub.get('sequenced_topics', []))} stamped topics, read back): {len(drops)}")
    if drops:
        text += ": " + "; ".join(
            f"at {d['t_start_s']:.1f}-{d['t_end_s']:.1f} s, {d['missing']} missing on "
            f"{d['topics']} topics (seconds within {NEAR_S:g} s with publisher ticks late: "
            f"{near(lags, d['t_start_s'], d['t_end_s'])}; with recorder loop gaps: "
            f"{near(stalls, d['t_start_s'], d['t_end_s'])})" for d in drops[:10])
    return text + "."


def _cpu_range(series: list[dict[str, Any]]) -> str:
    values = [s["cpu_percent"] for s in series]
    return f"{min(values):.0f}-{max(values):.0f}" if values else "-"


# --- main ---------------------------------------------------------------------------------------
def parse_args(argv: Optional[Sequence[str]] = None) -> argparse.Namespace:
    doc = __doc__.split("\n\n")[0] if __doc__ else None
    p = argparse.ArgumentParser(description=doc)
    p.add_argument("--quick", action="store_true",
                   help="short runs for development (20-s soak)")
    p.add_argument("--no-fastdds-profile", action="store_true",
                   help="leave Fast DDS's default transport in every process of the run "
                        "(by default they load the suite's profile, as the suite does)")
    p.add_argument("--messages", type=int, default=200_000, help="isolation: messages per run")
    p.add_argument("--repeats", type=int, default=5, help="isolation: runs per writer")
    p.add_argument("--flood-seconds", type=float, default=5.0, help="end to end: per case")
    p.add_argument("--e2e-rates", default="2000,5000", help="end to end: fixed total msg/s")
    p.add_argument("--nominal-seconds", type=float, default=60.0, help="the 1× run")
    p.add_argument("--soak-seconds", type=float, default=600.0, help="the soak run")
    # 5.5: the Python publisher skips the ticks it is late for (a loaded 2-core VM: 4.62x
    # effective when asked 5x), so the official run asks 5.5x to offer at least 5x
    p.add_argument("--soak-factor", type=float, default=5.5)
    p.add_argument("--domain-id", type=int, default=DOMAIN_ID)
    p.add_argument("--json", type=Path, help="also write the result here")
    p.add_argument("--markdown", type=Path, help="write a Markdown rendering here")
    p.add_argument("--stall-test", action="store_true",
                   help="run only the stall test: the suite at --stall-factor× for "
                   "--stall-seconds, the recorder's process frozen for each of --stalls, "
                   "with and without the recorder's Fast DDS profile")
    p.add_argument("--stall-seconds", type=float, default=30.0)
    p.add_argument("--stall-factor", type=float, default=5.0)
    p.add_argument("--stalls", default="0.3,1.0", help="stall durations [s], comma-separated")
    p.add_argument("--stall-variants", default="none,recorder",
                   help=f"where the profile is loaded, of {','.join(STALL_VARIANTS)}")
    p.add_argument("--stall-repeats", type=int, default=1)
    p.add_argument("--publisher", nargs=2, metavar=("SPEC", "OUT"), help=argparse.SUPPRESS)
    p.add_argument("--stall-recorder", nargs=2, metavar=("SPEC", "OUT"),
                   help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    variants = [v for v in args.stall_variants.split(",") if v]
    if any(v not in STALL_VARIANTS for v in variants):
        p.error(f"--stall-variants: each of {', '.join(STALL_VARIANTS)}")
    if args.quick:
        args.messages, args.repeats, args.flood_seconds = 30_000, 1, 3.0
        args.nominal_seconds, args.soak_seconds = 10.0, 20.0
    return args


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO,
                              capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def main(argv: Optional[Sequence[str]] = None) -> int:
    args = parse_args(argv)
    if args.publisher:
        return publisher_main(Path(args.publisher[0]), Path(args.publisher[1]))
    if args.stall_recorder:
        return stall_recorder_main(Path(args.stall_recorder[0]), Path(args.stall_recorder[1]))
    os.environ.update(isolated_env({"ROS_DOMAIN_ID": str(args.domain_id)}))
    profile: Optional[str] = None
    if not args.stall_test:
        # every suite process loads it (hilare.genom.transport): this process (the recorder,
        # before its first participant) and, by inheritance, the publisher child
        from hilare.genom.transport import FASTDDS_PROFILES_ENV, use_fastdds_profile
        if args.no_fastdds_profile:
            os.environ.pop(FASTDDS_PROFILES_ENV, None)
        else:
            profile = use_fastdds_profile()
    result: dict[str, Any] = {
        "benchmark": "recorder", "machine": machine_info(), "commit": git_commit(),
        "fastdds_profile": profile,
        "domain_id": args.domain_id, "quick": args.quick,
        "command": " ".join(["python", "scripts/bench_recorder.py", *(argv or sys.argv[1:])]),
        "target_ratio": TARGET_RATIO,
    }
    result["suite_mix"] = suite_table()
    with tempfile.TemporaryDirectory(prefix="bench_recorder_") as tmp:
        work = Path(tmp)
        if args.stall_test:
            result["stall_test"] = bench_stall(
                work, args.stall_factor, args.stall_seconds,
                [float(x) for x in args.stalls.split(",") if x.strip()],
                args.stall_variants.split(","), args.stall_repeats)
            return _finish(args, result, render_stall(result["stall_test"]))
        result["isolation"] = bench_isolation(work, args.messages, args.repeats)
        rates = [float(r) for r in args.e2e_rates.split(",") if r.strip()]
        result["e2e"] = bench_e2e(work, args.flood_seconds, rates, result["isolation"])
        result["suite_1x"] = bench_suite(work, 1.0, args.nominal_seconds, "suite_1x")
        result["suite_soak"] = bench_suite(work, args.soak_factor, args.soak_seconds,
                                           "suite_soak")
    return _finish(args, result, render_markdown(result))


def _finish(args: argparse.Namespace, result: dict[str, Any], markdown: list[str]) -> int:
    result["loadavg_at_end"] = " ".join(f"{x:.2f}" for x in os.getloadavg())
    text = json.dumps(result, indent=2)
    print(text)
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(args.json, result)
    if args.markdown is not None:
        args.markdown.write_text("\n".join(["# Recorder benchmark", "", *markdown]) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())

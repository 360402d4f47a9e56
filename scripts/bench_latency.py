#!/usr/bin/env python3
"""End-to-end latency from a ``/scan`` publication to the ``/cmd_vel`` change it causes, through
Laser → Avoid → Loco, each module in its own process, with the raw rclpy hop latency measured
in the same run (issue 4, item 6; target p99 ≤ one Avoid period + 3 ms).

Set-up. Three module processes (``laser``, ``avoid``, ``loco``, the installed entry points with
their ``config/*.yaml``; Avoid with ``use_us:=false``: the chain under test is Laser → Avoid →
Loco and nothing publishes sonar segments) and three plain rclpy relay processes (this script
with ``--relay-stage 1|2|3``), on a private ``ROS_DOMAIN_ID`` (78 unless ``--domain-id``) with
localhost-only discovery. Every process runs on the wall clock (no ``use_sim_time``): the
quantity measured is a wall-clock delay, as on the robot; a ``/clock`` driven from here would
quantise every timer to the clock's step and add a clock hop to every wake-up.

This process plays the robot and the executive: it publishes ``/odom`` at 50 Hz (the pose
integrated from the last ``/cmd_vel``, ideal kinematics) and a 361-beam ``/scan`` at 10 Hz
(the hilare2 laser: nothing in range), asks Avoid to ``goto`` a goal 10 km straight ahead (Avoid
then has Loco ``track`` ``/avoid/ref``) and waits until ``/cmd_vel`` is steady at cruise speed.
An event is then one scan showing a wall 0.35 m in front of the body, published at a random
time 50-150 ms after the previous scan (so its phase relative to the three module timers is
uniform), followed by 0.4 s of the same wall, then free scans until the robot cruises steadily
again. Timestamps are the DDS ones of ``MessageInfo`` (system clock, same machine):
``t0`` taken just before the event scan is published; the first ``/laser/segments`` whose
``acquired`` is that scan's stamp; the first ``/avoid/ref`` whose (v, ω) differs from the one
before the event; the first ``/cmd_vel`` whose (v, ω) differs from the one before. The hops are
differences of the reception times in this process (so they add up to the total).

The events are spread over several starts of the six processes (``--starts``, default 5):
the module timers run free with periods of 50, 50 and 25 ms, so within one start Avoid wakes
at a fixed offset after Laser and Loco at a fixed offset after Avoid; only a new start draws
new offsets. Without restarts the result would be that of one draw of the timer phases.

Raw floor, in the same run and interleaved with the events (two pings per event, while the
chain is cruising): a LaserScan of the same size is published on ``/bench_raw/scan``; relay 1
answers each one in its subscription callback with a Segments on ``/bench_raw/segments``,
relay 2 with a Reference, relay 3 with a Twist; same QoS as the modules' topics. The difference
between a module hop and the raw hop is the module's period wait (up to one period: the
modules read their inputs from a cache when their timer fires) plus its codel and framework.

    scripts/run.sh python scripts/bench_latency.py [--events 200] [--starts 5] [--quick]
        [--json PATH] [--domain-id 78]

Prints the Markdown section (``render_markdown``); ``--json`` also writes the data.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Optional

import numpy as np
from bench_common import (
    MS_PER_S,
    JsonDict,
    fmt,
    kill_child,
    machine_info,
    markdown_table,
    start_child,
    stop_child,
    summarize,
    tail,
    write_json_atomic,
)

SECTION_TITLE = ("## 12. End-to-end latency: /scan to cmd_vel through Laser, Avoid and Loco in "
                 "separate processes")
DEFAULT_DOMAIN_ID = 78
DEFAULT_EVENTS = 200
QUICK_EVENTS = 30
DEFAULT_STARTS = 5
QUICK_STARTS = 2
WARMUP_EVENTS = 3
"""Events run first and not counted (first activations, caches)."""
TARGET_EXTRA_MS = 3.0
"""The target: p99 ≤ one Avoid period + this."""

ODOM_PERIOD_S = 0.02
SCAN_PERIOD_S = 0.1            # the hilare2 laser's rate_hz 10
EVENT_DELAY_S = (0.05, 0.15)   # event scan this long after the previous scan (uniform)
HOLD_S = 0.4                   # the wall stays this long
WALL_X = 0.80                  # [m] wall across the path, base_link (body front at 0.45)
WALL_HALF_WIDTH = 1.5          # [m]
GOAL_DISTANCE = 10_000.0       # [m] ahead of the start
STEADY_COUNT = 8               # cmd_vel samples (200 ms at 40 Hz) ...
STEADY_TOL_V = 1e-3            # ... within these of each other count as steady
STEADY_TOL_W = 2e-3
CRUISE_FRACTION = 0.9          # ... and v at least this fraction of the cruise speed
CHANGE_V = 2e-3                # a change of (v, ω) at least this large reflects the event
CHANGE_W = 5e-3
EVENT_TIMEOUT_S = 1.0          # no cmd_vel change by then: the event is counted as missed
RECOVER_TIMEOUT_S = 20.0
MIN_GAP_S = 0.3                # after the wall is gone, at least this before the next event
RAW_PINGS_PER_EVENT = 2
RAW_TIMEOUT_S = 1.0
STARTUP_TIMEOUT_S = 60.0
MODEL_SAMPLES = 200_000
STAMP_TOL_NS = 10_000          # Laser keeps the scan stamp as float seconds (~0.2 µs steps)
SAME_CYCLE_S = 0.005           # /avoid/segments and /avoid/ref this close: one Avoid cycle

RAW_TOPICS = ("/bench_raw/scan", "/bench_raw/segments", "/bench_raw/ref", "/bench_raw/cmd_vel")
PERIOD_WAITING: frozenset[str] = frozenset()
"""Modules whose output waits for their period, for this benchmark's event (a wall inside
the braking distance): none. Laser writes on a scan's arrival, Avoid runs its safety filter
on the new segments at once, Loco commands a reference on its arrival. An obstacle that only
changes the potential field, outside the braking distance, still waits for Avoid's cycle."""
MODULES = {"laser": ("hilare", "laser"), "avoid": ("hilare_avoid", "avoid"),
           "loco": ("hilare", "loco")}
MODULE_OVERRIDES: dict[str, dict[str, str]] = {"avoid": {"use_us": "false"}}
HOPS = (("scan_to_segments", "/scan → /laser/segments", "laser"),
        ("segments_to_ref", "/laser/segments → /avoid/ref", "avoid"),
        ("ref_to_cmd", "/avoid/ref → /cmd_vel", "loco"))


def log(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


# --- QoS and messages (imported lazily: the relay children and the driver need rclpy) ------
def stream_qos() -> Any:
    from hilare.genom.poster import STREAM_QOS
    return STREAM_QOS


def poster_qos() -> Any:
    from hilare.genom.poster import POSTER_QOS
    return POSTER_QOS


def cmd_qos() -> Any:
    from rclpy.qos import QoSProfile
    return QoSProfile(depth=10)  # Loco's /cmd_vel publisher


def wall_ranges(n: int, angle_min: float, increment: float, laser_x: float,
                free: float) -> list[float]:
    """Ranges of a wall across the path at ``WALL_X`` (base_link), ``free`` elsewhere."""
    angles = angle_min + increment * np.arange(n)
    depth = WALL_X - laser_x
    with np.errstate(divide="ignore"):
        r = depth / np.cos(angles)
        hit = (np.cos(angles) > 0) & (np.abs(depth * np.tan(angles)) <= WALL_HALF_WIDTH)
    return np.where(hit, r, free).astype(float).tolist()


# --- the raw relay children ---------------------------------------------------------------
def relay_main(stage: int) -> int:
    """Relay ``stage`` of the raw chain: answer each message in its callback."""
    import rclpy
    from geometry_msgs.msg import Twist
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.node import Node
    from sensor_msgs.msg import LaserScan

    from hilare_msgs.msg import Reference, Segment2D, Segments

    rclpy.init()
    node = Node(f"raw_relay_{stage}")
    if stage == 1:
        pub = node.create_publisher(Segments, RAW_TOPICS[1], poster_qos())

        def on_scan(msg: LaserScan) -> None:
            out = Segments()
            out.header.frame_id = msg.header.frame_id
            out.header.stamp = msg.header.stamp
            out.acquired = msg.header.stamp
            out.segments.append(Segment2D(x1=WALL_X, y1=-WALL_HALF_WIDTH, x2=WALL_X,
                                          y2=WALL_HALF_WIDTH, distance=WALL_X))
            pub.publish(out)
        node.create_subscription(LaserScan, RAW_TOPICS[0], on_scan, stream_qos())
    elif stage == 2:
        pub2 = node.create_publisher(Reference, RAW_TOPICS[2], poster_qos())

        def on_segments(msg: Segments) -> None:
            out = Reference(v=0.3, w=0.1, pose_valid=False)
            out.header.frame_id = msg.header.frame_id
            out.header.stamp = msg.header.stamp
            pub2.publish(out)
        node.create_subscription(Segments, RAW_TOPICS[1], on_segments, poster_qos())
    else:
        pub3 = node.create_publisher(Twist, RAW_TOPICS[3], cmd_qos())

        def on_ref(msg: Reference) -> None:
            out = Twist()
            out.linear.x = msg.v
            out.angular.z = msg.w
            out.linear.z = float(msg.header.frame_id.split("/")[-1])  # the ping number
            pub3.publish(out)
        node.create_subscription(Reference, RAW_TOPICS[2], on_ref, poster_qos())
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


# --- children -----------------------------------------------------------------------------
class Children:
    """The module and relay processes; all are stopped on exit, error or signal."""

    def __init__(self, log_dir: Path) -> None:
        self.log_dir = log_dir
        self.procs: dict[str, subprocess.Popen] = {}

    def start(self, name: str, cmd: list[str], env: dict[str, str]) -> None:
        self.procs[name] = start_child(cmd, env, self.log_dir / f"{name}.stderr")

    def check(self) -> None:
        for name, proc in self.procs.items():
            if proc.poll() is not None:
                raise RuntimeError(f"process {name} exited with {proc.returncode}: "
                                   f"{tail(self.log_dir / f'{name}.stderr', 600)}")

    def stop(self) -> None:
        for proc in self.procs.values():
            if proc.poll() is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(proc.pid, signal.SIGINT)
        for proc in self.procs.values():
            if not stop_child(proc):
                kill_child(proc)
        self.procs.clear()


def module_command(name: str) -> list[str]:
    from ament_index_python.packages import get_package_prefix, get_package_share_directory
    package, exe = MODULES[name]
    path = Path(get_package_prefix(package)) / "lib" / package / exe
    config = Path(get_package_share_directory(package)) / "config" / f"{name}.yaml"
    cmd = [sys.executable, str(path), "--ros-args", "--params-file", str(config)]
    for key, value in MODULE_OVERRIDES.get(name, {}).items():
        cmd += ["-p", f"{key}:={value}"]
    return cmd


# --- the driver -----------------------------------------------------------------------------
def _stamp_ns(t: Any) -> int:
    return int(t.sec) * 1_000_000_000 + int(t.nanosec)


class Driver:
    """Plays the robot (odometry, scans) and the executive, and times the events."""

    def __init__(self, events: int, seed: int) -> None:
        import rclpy
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from sensor_msgs.msg import LaserScan

        from hilare.genom.client import ModuleClient
        from hilare.models.robot import load_profile
        from hilare_msgs.msg import ControlPoster, Reference, Segments

        self.rclpy = rclpy
        self.Twist, self.Odometry, self.LaserScan = Twist, Odometry, LaserScan
        self.rng = random.Random(seed)
        self.events_wanted = events
        profile = load_profile("hilare2")
        spec = profile.laser
        angles = spec.angles()
        self.scan_fields = dict(angle_min=float(angles[0]), angle_max=float(angles[-1]),
                                angle_increment=float(spec.angle_increment),
                                range_min=float(spec.range_min), range_max=float(spec.range_max),
                                scan_time=SCAN_PERIOD_S)
        free = float(spec.range_max) + 1.0  # nothing in range (the sim gives > range_max)
        self.free_ranges = [free] * len(angles)
        self.wall_ranges = wall_ranges(len(angles), float(angles[0]),
                                       float(spec.angle_increment), spec.mount.x, free)
        self.v_cruise = float(profile.limits.v_max)
        self.frame = spec.frame_id

        rclpy.init()
        self.node = Node("bench_latency")
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        node = self.node
        self.scan_pub = node.create_publisher(LaserScan, "/scan", stream_qos())
        self.odom_pub = node.create_publisher(Odometry, "/odom", stream_qos())
        self.raw_pub = node.create_publisher(LaserScan, RAW_TOPICS[0], stream_qos())
        node.create_subscription(Twist, "/cmd_vel", self.on_cmd, cmd_qos())
        node.create_subscription(Segments, "/laser/segments", self.on_segments, poster_qos())
        node.create_subscription(Reference, "/avoid/ref", self.on_ref, poster_qos())
        node.create_subscription(Segments, "/avoid/segments", self.on_avoid_segments,
                                 poster_qos())
        node.create_subscription(Segments, RAW_TOPICS[1], self.on_raw(1), poster_qos())
        node.create_subscription(Reference, RAW_TOPICS[2], self.on_raw(2), poster_qos())
        node.create_subscription(Twist, RAW_TOPICS[3], self.on_raw(3), cmd_qos())
        self.control: dict[str, Any] = {}
        for name in MODULES:
            node.create_subscription(ControlPoster, f"/{name}/control",
                                     lambda m, n=name: self.control.__setitem__(n, m),
                                     poster_qos())
        self.avoid = ModuleClient(node, "avoid")
        self.goto: Any = None
        self.goto_reports: list[str] = []

        # robot state
        self.x = self.y = self.theta = 0.0
        self.v = self.w = 0.0
        self.last_odom = time.monotonic()
        self.cmds: list[tuple[float, float]] = []  # recent (v, ω) of /cmd_vel
        self.last_ref: Optional[tuple[float, float]] = None
        self.laser_outputs: list[int] = []  # source stamps of /laser/segments [ns]
        # event state
        self.wall_until = 0.0            # monotonic: wall shown until then
        self.next_scan = time.monotonic()
        self.next_odom = time.monotonic()
        self.armed_at: Optional[float] = None
        self.event: Optional[dict[str, Any]] = None
        self.settle_from = 0.0
        self.results: list[dict[str, Any]] = []
        self.missed: list[dict[str, Any]] = []
        self.warmup_left = WARMUP_EVENTS
        self.raw_due: list[float] = []
        self.raw_seq = 0
        self.raw: dict[int, dict[str, int]] = {}
        self.raw_lost = 0

    # ---------------------------------------------------------------- callbacks
    def on_cmd(self, msg: Any, info: dict[str, Any]) -> None:
        vw = (float(msg.linear.x), float(msg.angular.z))
        ev = self.event
        if ev is not None and "cmd" not in ev:
            v0, w0 = ev["cmd_before"]
            if abs(vw[0] - v0) >= CHANGE_V or abs(vw[1] - w0) >= CHANGE_W:
                ev["cmd"] = (info["received_timestamp"], info["source_timestamp"])
                ev["cmd_value"] = vw
        self.cmds.append(vw)
        del self.cmds[:-STEADY_COUNT]
        self.v, self.w = vw

    def on_segments(self, msg: Any, info: dict[str, Any]) -> None:
        self.laser_outputs.append(info["source_timestamp"])
        ev = self.event
        if ev is not None and "segments" not in ev \
                and abs(_stamp_ns(msg.acquired) - ev["t0"]) <= STAMP_TOL_NS:
            ev["segments"] = (info["received_timestamp"], info["source_timestamp"])
            ev["n_segments"] = len(msg.segments)

    def on_avoid_segments(self, msg: Any, info: dict[str, Any]) -> None:
        ev = self.event
        if ev is not None and "avoid_segments" not in ev and len(msg.segments) > 0:
            ev["avoid_segments"] = (info["received_timestamp"], info["source_timestamp"])

    def on_ref(self, msg: Any, info: dict[str, Any]) -> None:
        vw = (float(msg.v), float(msg.w))
        ev = self.event
        if ev is not None and "ref" not in ev and ev["ref_before"] is not None:
            v0, w0 = ev["ref_before"]
            if abs(vw[0] - v0) >= CHANGE_V or abs(vw[1] - w0) >= CHANGE_W:
                ev["ref"] = (info["received_timestamp"], info["source_timestamp"])
        self.last_ref = vw

    def on_raw(self, stage: int) -> Any:
        def callback(msg: Any, info: dict[str, Any]) -> None:
            if stage == 3:
                seq = round(msg.linear.z)
            else:
                seq = int(msg.header.frame_id.split("/")[-1])
            ping = self.raw.get(seq)
            if ping is not None and stage not in ping:
                ping[stage] = info["received_timestamp"]
        return callback

    # ---------------------------------------------------------------- publications
    def publish_odom(self, now: float) -> None:
        dt = now - self.last_odom
        self.last_odom = now
        self.x += self.v * math.cos(self.theta) * dt
        self.y += self.v * math.sin(self.theta) * dt
        self.theta = math.atan2(math.sin(self.theta + self.w * dt),
                                math.cos(self.theta + self.w * dt))
        msg = self.Odometry()
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.header.frame_id = "odom"
        msg.child_frame_id = "base_link"
        msg.pose.pose.position.x = self.x
        msg.pose.pose.position.y = self.y
        msg.pose.pose.orientation.z = math.sin(self.theta / 2.0)
        msg.pose.pose.orientation.w = math.cos(self.theta / 2.0)
        msg.twist.twist.linear.x = self.v
        msg.twist.twist.angular.z = self.w
        self.odom_pub.publish(msg)

    def make_scan(self, ranges: list[float], t_ns: int, frame: str) -> Any:
        from rclpy.time import Time
        msg = self.LaserScan(**self.scan_fields)
        msg.header.stamp = Time(nanoseconds=t_ns).to_msg()
        msg.header.frame_id = frame
        msg.ranges = ranges
        return msg

    def publish_scan(self, now: float) -> None:
        wall = now < self.wall_until or self.armed_at is not None
        msg = self.make_scan(self.wall_ranges if wall else self.free_ranges, time.time_ns(),
                             self.frame)
        if self.armed_at is not None:  # the event scan
            t0 = time.time_ns()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t0, 1_000_000_000)
            self.event = {"t0": t0, "t0_mono": now, "cmd_before": self.cmds[-1],
                          "ref_before": self.last_ref}
            self.scan_pub.publish(msg)
            self.armed_at = None
            self.wall_until = now + HOLD_S
        else:
            self.scan_pub.publish(msg)
        self.next_scan = now + SCAN_PERIOD_S

    def publish_raw(self) -> None:
        self.raw_seq += 1
        t0 = time.time_ns()
        msg = self.make_scan(self.wall_ranges, t0, f"raw/{self.raw_seq}")
        self.raw[self.raw_seq] = {0: time.time_ns()}
        self.raw_pub.publish(msg)

    # ---------------------------------------------------------------- control flow
    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.step()

    def step(self) -> None:
        now = time.monotonic()
        if now >= self.next_odom:
            self.publish_odom(now)
            self.next_odom += ODOM_PERIOD_S
            if self.next_odom < now:  # late: do not burst
                self.next_odom = now + ODOM_PERIOD_S
        if now >= self.next_scan:
            self.publish_scan(now)
        if self.raw_due and now >= self.raw_due[0] and self.event is None:
            self.raw_due.pop(0)
            self.publish_raw()
        due = min([self.next_odom, self.next_scan, *self.raw_due[:1]])
        self.executor.spin_once(timeout_sec=max(0.0, min(0.05, due - time.monotonic())))

    def steady(self) -> bool:
        if len(self.cmds) < STEADY_COUNT:
            return False
        vs = [c[0] for c in self.cmds]
        ws = [c[1] for c in self.cmds]
        return (max(vs) - min(vs) <= STEADY_TOL_V and max(ws) - min(ws) <= STEADY_TOL_W
                and min(vs) >= CRUISE_FRACTION * self.v_cruise)

    def wait(self, condition: Any, timeout: float, what: str, children: Children) -> None:
        deadline = time.monotonic() + timeout
        while not condition():
            if time.monotonic() > deadline:
                raise RuntimeError(f"timed out after {timeout} s waiting for {what} (last "
                                   f"cmd_vel (v, w): {self.cmds[-3:]}, goto reports "
                                   f"{self.goto_reports})")
            self.step()
            children.check()

    def start_goto(self, children: Children) -> None:
        from hilare_msgs.action import AvoidGoto
        self.goto = self.avoid.send("goto", AvoidGoto, x=self.x + GOAL_DISTANCE * math.cos(
            self.theta), y=self.y + GOAL_DISTANCE * math.sin(self.theta), tolerance=0.0,
            v_max=0.0)
        self.wait(lambda: self.goto.goal_handle is not None or self.goto.final.done(), 20.0,
                  "Avoid to accept goto", children)
        if self.goto.final.done():
            raise RuntimeError(f"goto refused: {self.goto.final.result().report}")

    def check_goto(self, children: Children) -> None:
        if self.goto is not None and self.goto.final.done():
            report = self.goto.final.result().report
            self.goto_reports.append(f"{report.name} {report.message}".strip())
            log(f"goto ended ({self.goto_reports[-1]}); restarting it")
            self.event = None
            self.armed_at = None
            self.start_goto(children)

    def run(self, children: Children) -> None:
        from hilare_msgs.action import AvoidGoto
        log("waiting for the modules...")
        self.avoid.action_client("goto", AvoidGoto)
        self.wait(self.avoid.servers_ready, STARTUP_TIMEOUT_S, "/avoid/goto", children)
        self.wait(lambda: len(self.laser_outputs) > 3 and all(n in self.control for n in MODULES),
                  STARTUP_TIMEOUT_S, "/laser/segments and the control posters", children)
        self.start_goto(children)

        def cruising() -> bool:
            self.check_goto(children)  # a goto ended by a stall of the machine is restarted
            return self.steady()
        self.wait(cruising, STARTUP_TIMEOUT_S, "a steady cruise", children)
        log(f"cruising at {self.cmds[-1][0]:.3f} m/s; {self.events_wanted} events "
            f"(+{WARMUP_EVENTS} warm-up)")
        settle_deadline = time.monotonic() + RECOVER_TIMEOUT_S
        while len(self.results) < self.events_wanted:
            self.step()
            children.check()
            self.check_goto(children)
            now = time.monotonic()
            ev = self.event
            if ev is not None:
                # /cmd_vel can arrive here before /avoid/ref: Loco commands a reference as
                # soon as it has it, and the two come through different processes
                complete = all(k in ev for k in ("segments", "ref", "cmd"))
                if complete or now - ev["t0_mono"] > EVENT_TIMEOUT_S:
                    self.finish_event(ev)
                    self.event = None
                    self.settle_from = self.wall_until + MIN_GAP_S
                    t_free = self.wall_until
                    self.raw_due = sorted(t_free + self.rng.uniform(0.05, 0.6)
                                          for _ in range(RAW_PINGS_PER_EVENT))
                    settle_deadline = now + RECOVER_TIMEOUT_S
                continue
            if self.armed_at is not None:
                continue
            if now >= self.settle_from and not self.raw_due and self.steady():
                delay = self.rng.uniform(*EVENT_DELAY_S)
                self.armed_at = now
                self.next_scan = now + delay  # uniform over 2-4 periods of every module
            elif now > settle_deadline:
                raise RuntimeError(f"no steady cruise within {RECOVER_TIMEOUT_S} s after an "
                                   f"event (last cmd_vel {self.cmds[-1:]})")
        self.spin_for(0.3)  # the last raw pings and control posters

    def finish_event(self, ev: dict[str, Any]) -> None:
        if self.warmup_left > 0:
            self.warmup_left -= 1
            return
        t0 = ev["t0"]
        phase = None
        before = [s for s in self.laser_outputs[-40:] if s <= t0]
        if before:
            phase = (t0 - before[-1]) / 1e9
        record: dict[str, Any] = {"t0_ns": t0, "laser_phase_s": phase,
                                  "n_segments": ev.get("n_segments")}
        for key in ("segments", "avoid_segments", "ref", "cmd"):
            if key in ev:
                record[f"{key}_recv_ns"], record[f"{key}_src_ns"] = ev[key]
        if all(k in ev for k in ("segments", "ref", "cmd")):
            self.results.append(record)
            if len(self.results) % 25 == 0:
                log(f"  {len(self.results)} events")
        else:
            self.missed.append(record)
            log(f"  event missed: saw {sorted(k for k in ev if k in ('segments', 'ref', 'cmd'))}")

    def raw_samples(self) -> list[dict[str, int]]:
        complete = [p for p in self.raw.values() if all(k in p for k in (0, 1, 2, 3))]
        self.raw_lost = len(self.raw) - len(complete)
        return complete

    def control_tasks(self) -> JsonDict:
        out: JsonDict = {}
        for name, msg in self.control.items():
            for task in msg.tasks:
                out[name] = {"task": task.name, "period_s": float(task.period),
                             "mean_duration_ms": float(task.mean_duration) * MS_PER_S,
                             "max_duration_ms": float(task.max_duration) * MS_PER_S,
                             "steps": int(task.steps), "overruns": int(task.overruns),
                             "missed_periods": int(task.missed_periods)}
        return out

    def close(self) -> None:
        with contextlib.suppress(Exception):
            self.executor.shutdown()
            self.node.destroy_node()
        self.rclpy.try_shutdown()


# --- analysis -------------------------------------------------------------------------------
def _ms(values: list[float]) -> JsonDict:
    return summarize([v / 1e9 for v in values])


def per_start(results: list[dict[str, Any]]) -> JsonDict:
    """One process start: the hops' medians (Avoid's and Loco's are the timers' phase offsets
    plus the codels) and the total's p50/p99."""
    def hop(a: str, b: str) -> list[float]:
        return [(r[b] - r[a]) / 1e9 for r in results]
    return {
        "n": len(results),
        "scan_to_segments": summarize(hop("t0_ns", "segments_recv_ns")),
        "segments_to_ref": summarize(hop("segments_recv_ns", "ref_recv_ns")),
        "ref_to_cmd": summarize(hop("ref_recv_ns", "cmd_recv_ns")),
        "total": summarize(hop("t0_ns", "cmd_recv_ns")),
    }


def analyse(results: list[dict[str, Any]], raw: list[dict[str, int]], periods: dict[str, float],
            seed: int, tasks: list[JsonDict]) -> JsonDict:
    """Hop and total statistics, the raw floor and the period-wait model."""
    def hop(a: str, b: str) -> list[float]:
        return [r[b] - r[a] for r in results]

    for r in results:
        r["t0_recv_ns"] = r["t0_ns"]
    module = {
        "scan_to_segments": hop("t0_recv_ns", "segments_recv_ns"),
        "segments_to_ref": hop("segments_recv_ns", "ref_recv_ns"),
        "ref_to_cmd": hop("ref_recv_ns", "cmd_recv_ns"),
        "total": hop("t0_recv_ns", "cmd_recv_ns"),
    }
    published = {  # publication (DDS source) times of each module's output
        "scan_to_segments": [r["segments_src_ns"] - r["t0_ns"] for r in results],
        "segments_to_ref": [r["ref_src_ns"] - r["segments_src_ns"] for r in results],
        "ref_to_cmd": [r["cmd_src_ns"] - r["ref_src_ns"] for r in results],
        "total": [r["cmd_src_ns"] - r["t0_ns"] for r in results],
    }
    raw_hops = {
        "scan_to_segments": [p[1] - p[0] for p in raw],
        "segments_to_ref": [p[2] - p[1] for p in raw],
        "ref_to_cmd": [p[3] - p[2] for p in raw],
        "total": [p[3] - p[0] for p in raw],
    }
    same_cycle = sum(1 for r in results if "avoid_segments_src_ns" in r
                     and abs(r["avoid_segments_src_ns"] - r["ref_src_ns"]) <= SAME_CYCLE_S * 1e9)
    rng = np.random.default_rng(seed)
    model: JsonDict = {}
    waits = {}
    for key, _, name in HOPS:
        period = periods[name]
        waits[key] = (rng.uniform(0.0, period, MODEL_SAMPLES) if name in PERIOD_WAITING
                      else np.zeros(MODEL_SAMPLES))
        base = np.asarray(raw_hops[key], dtype=float) / 1e9
        draw = rng.choice(base, MODEL_SAMPLES) if base.size else np.zeros(MODEL_SAMPLES)
        model[key] = summarize((draw + waits[key]).tolist())
    raw_total = np.asarray(raw_hops["total"], dtype=float) / 1e9
    raw_draw = rng.choice(raw_total, MODEL_SAMPLES) if raw_total.size else np.zeros(
        MODEL_SAMPLES)
    waits_total = sum(waits.values())
    model["total"] = summarize((raw_draw + waits_total).tolist())
    model["waits_only_total"] = summarize(waits_total.tolist())
    excess_p50_ms = {key: (_ms(module[key])["p50_ms"] or 0.0) - (model[key]["p50_ms"] or 0.0)
                     for key in (*(h[0] for h in HOPS), "total")}
    # no period is waited for (PERIOD_WAITING); each codel's mean duration (control
    # posters) is added to the raw hops
    codel_s = {name: float(np.mean([t[name]["mean_duration_ms"] for t in tasks if name in t]))
               / MS_PER_S for name in MODULES}
    model["only_avoid_waits_total"] = summarize((raw_draw + waits_total
                                                 + sum(codel_s.values())).tolist())
    model["codel_mean_ms"] = {k: v * MS_PER_S for k, v in codel_s.items()}
    phases = [r["laser_phase_s"] for r in results if r.get("laser_phase_s") is not None]
    bins = np.histogram(np.mod(phases, periods["laser"]), bins=10,
                        range=(0.0, periods["laser"]))[0].tolist() if phases else []
    return {
        "module": {k: _ms(v) for k, v in module.items()},
        "module_published": {k: _ms(v) for k, v in published.items()},
        "raw": {k: _ms(v) for k, v in raw_hops.items()},
        "model": model,
        "excess_p50_ms": excess_p50_ms,
        "avoid_same_cycle": same_cycle,
        "laser_phase_histogram": bins,
        "samples_ms": {k: [round(x / 1e6, 3) for x in v] for k, v in module.items()},
        "raw_samples_ms": {k: [round(x / 1e6, 3) for x in v] for k, v in raw_hops.items()},
    }


# --- Markdown -------------------------------------------------------------------------------
def _cells(stats: JsonDict, keys: tuple[str, ...] = ("p50_ms", "p99_ms", "max_ms")) -> list[str]:
    return [fmt(stats.get(k), ".1f" if abs(stats.get(k) or 0) >= 10 else ".2f") for k in keys]


def _task_rows(tasks: list[JsonDict]) -> list[list[str]]:
    rows = []
    for name in MODULES:
        mine = [t[name] for t in tasks if name in t]
        if not mine:
            continue
        rows.append([f"{name} `{mine[0]['task']}`", f"{mine[0]['period_s'] * MS_PER_S:.0f}",
                     fmt(float(np.mean([t["mean_duration_ms"] for t in mine])), ".3f"),
                     fmt(max(t["max_duration_ms"] for t in mine), ".2f"),
                     fmt(sum(t["steps"] for t in mine)), fmt(sum(t["overruns"] for t in mine)),
                     fmt(sum(t["missed_periods"] for t in mine))])
    return rows


def render_markdown(data: dict) -> str:
    """Section 12 of BENCHMARKS.md from the JSON this script writes."""
    lines = [SECTION_TITLE, ""]
    stats = data.get("stats")
    if not stats or not stats.get("module", {}).get("total", {}).get("n"):
        return "\n".join([*lines, "Not measured (no data)."])
    periods = data["periods_s"]
    t_l, t_a, t_lo = (periods[n] * MS_PER_S for n in ("laser", "avoid", "loco"))
    target = data["target_p99_ms"]
    total = stats["module"]["total"]
    raw_total = stats["raw"]["total"]
    machine = data.get("machine", {})
    starts = data.get("starts", 1)
    lines += [
        "`scripts/bench_latency.py`: Laser, Avoid and Loco each in its own process (installed "
        "entry points, `config/*.yaml`, Avoid with `use_us:=false`), all on the wall clock; the "
        "benchmark process plays the robot (`/odom` at 50 Hz integrated from `/cmd_vel`, a "
        "361-beam `/scan` at 10 Hz) and has Avoid `goto` a goal far ahead, so that Loco tracks "
        "`/avoid/ref` at cruise speed. An event is one scan suddenly showing a wall "
        f"{WALL_X - 0.45:.2f} m in front of the body, published at a random time "
        f"({EVENT_DELAY_S[0] * 1000:.0f}-{EVENT_DELAY_S[1] * 1000:.0f} ms after the previous "
        "scan, so uniform in phase against the module timers); measured from just before its "
        "publication to the reception here of the first `/laser/segments` of that scan, the "
        "first `/avoid/ref` and the first `/cmd_vel` whose (v, ω) changed (DDS timestamps, "
        "system clock, one machine). The events are spread over "
        f"{starts} starts of the processes, each start drawing new phases of the three "
        "free-running timers. Raw rclpy floor in the same run, interleaved with the events "
        f"({RAW_PINGS_PER_EVENT} pings per event): three plain rclpy relay processes answering "
        "in their subscription callbacks (LaserScan → Segments → Reference → Twist, same QoS).",
        "",
        f"Command: `{data.get('command', '-')}`; {data['events']} events (+{WARMUP_EVENTS} "
        f"warm-up per start), {data.get('missed', 0)} missed, {raw_total['n']} raw pings "
        f"({data.get('raw_lost', 0)} lost); {fmt(data.get('seconds'), '.0f')} s.",
        "",
        f"Machine: {machine.get('platform')}, {machine.get('cpu_model')} x "
        f"{machine.get('cpu_count')}, Python {machine.get('python')}, rclpy "
        f"{machine.get('rclpy')}; commit `{data.get('commit', '-')}`; load average at start "
        f"{machine.get('loadavg_at_start')}, at end {data.get('loadavg_at_end', '-')}.",
        "",
    ]
    load = float(str(machine.get("loadavg_at_start", "0")).split()[0] or 0.0)
    if load > 1.0:
        lines += [f"*Shared machine:* 1-min load {load:.2f} at start on "
                  f"{machine.get('cpu_count')} cores. The tails (the raw floor's p99 of "
                  f"{fmt(raw_total.get('p99_ms'), '.1f')} ms, the codels' maxima and missed "
                  "periods below) are stalls of the machine; the medians and the structure are "
                  "the chain's.", ""]
    rows = []
    for key, label, name in (*HOPS, ("total", "**total** /scan → /cmd_vel", "")):
        m, r, mod = stats["module"][key], stats["raw"][key], stats["model"][key]
        period = periods[name] * MS_PER_S if name else t_l + t_a + t_lo
        rows.append([label, f"{name or 'sum'} ({period:.0f} ms)", fmt(m.get("n")),
                     *_cells(m), fmt(m.get("min_ms"), ".2f"), *_cells(r, ("p50_ms", "p99_ms")),
                     *_cells(mod, ("p50_ms", "p99_ms"))])
    lines.append(markdown_table(
        ["hop", "module (period)", "n", "p50 ms", "p99 ms", "max ms", "min ms",
         "raw rclpy p50 ms", "raw p99 ms", "model p50 ms", "model p99 ms"], rows))
    lines += [
        "",
        "Model: the raw hop (resampled from the raw pings), plus a wait uniform in [0, "
        "period] for a module that waits for its period (none, for this event).",
        "",
    ]
    per = data.get("per_start", [])
    if per:
        lines.append(markdown_table(
            ["start", "n", "Laser hop p50 / p99 ms", "Avoid hop p50 ms", "Loco hop p50 ms",
             "total p50 ms", "total p99 ms"],
            [[str(k + 1), fmt(b["n"]),
              " / ".join(_cells(b["scan_to_segments"], ("p50_ms", "p99_ms"))),
              *_cells(b["segments_to_ref"], ("p50_ms",)), *_cells(b["ref_to_cmd"], ("p50_ms",)),
              *_cells(b["total"], ("p50_ms", "p99_ms"))] for k, b in enumerate(per)]))
        lines.append("")
    tasks = data.get("tasks", [])
    if isinstance(tasks, dict):
        tasks = [tasks]
    if tasks:
        lines += [markdown_table(["module task", "period ms", "codel mean ms", "codel max ms",
                                  "wake-ups", "overruns", "missed periods"], _task_rows(tasks)),
                  "", "(From the modules' control posters at the end of each start: means "
                  "averaged, maxima and counts over the starts.)", ""]
    fixed = stats["model"]["only_avoid_waits_total"]
    codel = stats["model"].get("codel_mean_ms", {})
    verdict = "PASS" if (total.get("p99_ms") or math.inf) <= target else "MISS"
    lines += [
        "**Structure.** Laser segments each scan and writes `/laser/segments` in the scan's "
        "callback; Avoid checks the command it sent against those new segments at once with "
        "its cycle's safety filter (closing constraints and braking cap) and, when the robot "
        "could no longer stop before what the scan shows, sends the braking command then; "
        "Loco commands each new `/avoid/ref` when it arrives. For this event (a wall inside "
        "the braking distance at cruise speed) no module waits for its period: the chain is "
        "three hops and three callbacks. Avoid's full cycle (potential field, state machine) "
        f"still runs every {t_a:.0f} ms, so an obstacle that only bends the path, outside "
        "the braking distance, waits up to one Avoid period. Before this design every module "
        f"read its input at its own period and a scan waited up to {t_l + t_a + t_lo:.0f} ms "
        "in all (p50 70.9 ms, p99 156 ms on commit 8690407; with Laser and Loco acting on "
        "arrival and Avoid on its period, p50 41.6 ms, p99 106.6 ms on 2a1b740). The raw "
        f"rclpy chain of the same three hops takes p50 {fmt(raw_total['p50_ms'], '.2f')} ms, "
        f"p99 {fmt(raw_total['p99_ms'], '.2f')} ms in this run.",
        "",
        "Model (the raw hops resampled + the codels' mean durations "
        + ", ".join(f"{k} {v:.2f} ms" for k, v in codel.items())
        + f"): p50 {fmt(fixed['p50_ms'], '.1f')} ms, p99 {fmt(fixed['p99_ms'], '.1f')} ms "
        f"against the {target:.0f} ms target. A p99 above the model's is the machine's "
        "stalls (the raw floor's own p99 above).",
        "",
        f"Checks: in {stats['avoid_same_cycle']} of {total.get('n')} events `/avoid/ref` "
        "changed in the Avoid cycle that first published the wall in `/avoid/segments`; "
        "phase of the event scans after Laser's last write (10 bins over its period): "
        f"{stats['laser_phase_histogram']}. Goto restarts: {len(data.get('goto_reports', []))}.",
        "",
        f"**Verdict: {verdict}** — p99 {fmt(total.get('p99_ms'), '.1f')} ms "
        f"(p50 {fmt(total.get('p50_ms'), '.1f')} ms, max {fmt(total.get('max_ms'), '.1f')} ms) "
        f"against the target p99 ≤ {t_a:.0f} + {TARGET_EXTRA_MS:g} = {target:.0f} ms.",
    ]
    return "\n".join(lines)


# --- main -----------------------------------------------------------------------------------
def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True,
                              text=True, check=True,
                              cwd=Path(__file__).resolve().parent).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def parse_args(argv: Optional[list[str]] = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--events", type=int, default=None,
                        help=f"timed events (default {DEFAULT_EVENTS}, --quick {QUICK_EVENTS})")
    parser.add_argument("--quick", action="store_true", help=f"{QUICK_EVENTS} events")
    parser.add_argument("--json", type=Path, default=None, help="write the data here")
    parser.add_argument("--starts", type=int, default=None,
                        help=f"process starts the events are spread over (default "
                             f"{DEFAULT_STARTS}, --quick {QUICK_STARTS}): each start draws "
                             "new phases of the module timers")
    parser.add_argument("--domain-id", type=int, default=DEFAULT_DOMAIN_ID)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--relay-stage", type=int, choices=(1, 2, 3), help=argparse.SUPPRESS)
    return parser.parse_args(argv)


def run_block(block: int, events: int, seed: int, env: dict[str, str], log_dir: Path
              ) -> JsonDict:
    """Start the six processes, time ``events`` events, stop everything (even on error)."""
    children = Children(log_dir / f"start{block}")
    children.log_dir.mkdir(parents=True, exist_ok=True)
    driver: Optional[Driver] = None
    try:
        for name in MODULES:
            children.start(name, module_command(name), env)
        for stage in (1, 2, 3):
            children.start(f"relay{stage}", [sys.executable, str(Path(__file__).resolve()),
                                             "--relay-stage", str(stage)], env)
        driver = Driver(events, seed)
        driver.run(children)
        for r in driver.results:
            r["start"] = block
        return {"results": driver.results, "missed": driver.missed, "raw": driver.raw_samples(),
                "raw_lost": driver.raw_lost, "tasks": driver.control_tasks(),
                "goto_reports": driver.goto_reports}
    except BaseException:
        log(f"failed; process logs in {children.log_dir}")
        for name in children.procs:
            text = tail(children.log_dir / f"{name}.stderr", 800).strip()
            if text:
                log(f"--- {name}:\n{text}")
        raise
    finally:
        children.stop()
        if driver is not None:
            driver.close()


def main(argv: Optional[list[str]] = None) -> int:
    args = parse_args(argv)
    if args.relay_stage is not None:
        return relay_main(args.relay_stage)
    events = args.events or (QUICK_EVENTS if args.quick else DEFAULT_EVENTS)
    starts = max(1, min(events, args.starts or (QUICK_STARTS if args.quick else DEFAULT_STARTS)))
    os.environ["ROS_DOMAIN_ID"] = str(args.domain_id)
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.pop("ROS_STATIC_PEERS", None)
    env = dict(os.environ)
    machine = machine_info()
    started = time.monotonic()
    command = "scripts/run.sh python scripts/bench_latency.py" + "".join(
        f" {a}" for a in (argv if argv is not None else sys.argv[1:]))

    def on_signal(signum: int, _frame: Any) -> None:
        raise KeyboardInterrupt(f"signal {signum}")
    signal.signal(signal.SIGTERM, on_signal)

    log_dir = Path(tempfile.mkdtemp(prefix="bench_latency_"))
    blocks = []
    for block in range(starts):
        n = events // starts + (1 if block < events % starts else 0)
        log(f"start {block + 1}/{starts}: {n} events")
        blocks.append(run_block(block, n, args.seed + block, env, log_dir))
    results = [r for b in blocks for r in b["results"]]
    raw = [p for b in blocks for p in b["raw"]]
    tasks = blocks[-1]["tasks"]
    periods = {name: tasks[name]["period_s"] for name in MODULES}
    avoid_ms = periods["avoid"] * MS_PER_S
    data: JsonDict = {
        "benchmark": "latency_scan_to_cmd_vel",
        "command": command,
        "events": len(results),
        "starts": starts,
        "missed": sum(len(b["missed"]) for b in blocks),
        "raw_lost": sum(b["raw_lost"] for b in blocks),
        "periods_s": periods,
        "target_p99_ms": avoid_ms + TARGET_EXTRA_MS,
        "stats": analyse(results, raw, periods, args.seed, [b["tasks"] for b in blocks]),
        "per_start": [per_start(b["results"]) for b in blocks],
        "tasks": [b["tasks"] for b in blocks],
        "goto_reports": [g for b in blocks for g in b["goto_reports"]],
        "domain_id": args.domain_id,
        "machine": machine,
        "commit": git_commit(),
        "loadavg_at_end": " ".join(f"{x:.2f}" for x in os.getloadavg()),
        "seconds": time.monotonic() - started,
    }
    total = data["stats"]["module"]["total"]
    data["verdict"] = "PASS" if (total.get("p99_ms") or math.inf) <= data["target_p99_ms"] \
        else "MISS"
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        write_json_atomic(args.json, data)
        log(f"wrote {args.json}")
    print(render_markdown(data))
    return 0


if __name__ == "__main__":
    sys.exit(main())

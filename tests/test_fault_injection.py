"""Fault injection (issue 8, item 3): modules killed, sensors dropping out or sending NaN,
request floods, the clock jumping back, a module started before the simulator.

Every case asserts outcomes: final reports, the robot's speed on ``/sim/truth`` (ground truth,
simulated time), counters, control poster fields. Bounds on stopping are measured on simulated
time and split in two: the time until the robot starts braking (the fault's detection, set by
the timeouts of the modules and the simulator), then the braking itself, which the base does at
its deceleration limit (``a_max`` = 0.3 m/s² on Hilare2: 1.3 s from 0.4 m/s), so no chain can
bring it to rest faster than ``v / a_max`` after the detection.

Already covered elsewhere, not repeated here:

- a sensor poster going stale while the robot moves, the robot stopping, for SBC
  (``tests/test_sbc_node.py::test_a_sensor_going_stale_stops_the_robot_with_stale_poster``)
  and Band (``tests/test_band_node.py::
  test_build_posts_the_bubbles_and_a_stale_laser_stops_the_run``)
  with the Laser module removed mid-run; Avoid with a laser that never arrives
  (``tests/test_avoid_pilo.py::test_avoid_stops_the_robot_when_its_sensors_go_stale``); Loco
  tracking a reference that stops (``tests/test_base_chain.py::
  test_track_a_reference_poster_then_stop_when_it_goes_stale``). Here: the sensor stream
  itself stops (``/scan`` or ``/sonar``, the modules alive) under Avoid.
- single malformed readings (NaN sonar, mis-sized scan, unknown frames) counted and survived
  (``tests/test_base_chain.py::test_bad_sensor_data_and_bad_requests_are_reported_not_fatal``).
  Here: a storm of them while the robot drives at an obstacle.
- about 100 requests per second of every kind on a 10 ms task, the period holding, every
  request answered, overruns counted and shown in the control poster, for the framework's
  ``counter`` module in process (``src/hilare/test/test_module_ros.py::
  test_request_flood_the_period_holds_and_every_request_is_answered``,
  ``test_overruns_are_counted_when_a_step_is_longer_than_the_period``). Here: Loco in its own
  process, on the simulator's clock, while it drives.
"""

from __future__ import annotations

import dataclasses
import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hilare.genom.client import ModuleClient
from hilare.genom.poster import STREAM_QOS, PosterReader
from hilare_msgs.action import AvoidGoto
from hilare_msgs.msg import ControlPoster, RobotPosition, Segments, SimTruth
from hilare_msgs.srv import Abort
from hilare_sim.processes import ProcessRuntime, executable
from hilare_sim.scenario import InProcessRuntime
from hilare_sim.scenario_spec import Scenario, load_scenario, module_parameters

A_MAX = 0.3  # [m/s²] Hilare2's deceleration limit (profiles/hilare2.yaml)
REST = 1e-3  # [m/s], [rad/s]: at rest


def stamp_of(msg: Any) -> float:
    return float(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)


def braking(truth: list[SimTruth], since: float) -> tuple[float, float, float]:
    """(time braking began, the speed then, time at rest) after ``since``, on sim time.

    Braking is the run of samples that ends at rest in which the speed falls by at least
    half the deceleration limit between samples (the truth comes every 50 ms)."""
    samples = [t for t in truth if stamp_of(t) >= since]
    rest = next((k for k, t in enumerate(samples) if abs(t.v) < REST and abs(t.w) < REST),
                None)
    assert rest is not None, f"the robot never came to rest after t = {since:.2f} s"
    began = rest
    while began > 0:
        dt = stamp_of(samples[began]) - stamp_of(samples[began - 1])
        before = abs(samples[began - 1].v)
        if before - abs(samples[began].v) < min(0.5 * A_MAX * dt, before) - 1e-12:
            break
        began -= 1
    return stamp_of(samples[began]), abs(samples[began].v), stamp_of(samples[rest])


# ---------------------------------------------------------------- sensors, in process
@pytest.fixture
def avoid_run() -> Iterator[tuple[InProcessRuntime, list[SimTruth]]]:
    runtime = InProcessRuntime(load_scenario({
        "name": "fault_injection", "world": "empty_room", "start": {"x": 1.0, "y": 2.5},
        "modules": ["loco", "us", "laser", "avoid"], "script": [{"sleep": 1.0}]}))
    truth: list[SimTruth] = []
    PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=truth.append,
                 qos=STREAM_QOS)
    try:
        yield runtime, truth
    finally:
        runtime.close()


def _goto_at_speed(runtime: InProcessRuntime, truth: list[SimTruth], x: float,
                   y: float) -> Any:
    client = ModuleClient(runtime.executive, "avoid")
    client.action_client("goto", AvoidGoto)
    runtime.wait_wall(client.servers_ready, 10.0, "the avoid servers")
    runtime.run_for(0.5)
    goto = client.send("goto", AvoidGoto, x=x, y=y)
    runtime.run_until(lambda: bool(truth) and truth[-1].v > 0.25, 20.0, "the robot at speed")
    return client, goto


@pytest.mark.timeout(120)
@pytest.mark.parametrize("stream", ["scan", "sonar"])
def test_a_sensor_stream_dropout_ends_the_goto_stale_and_stops_the_robot(
        avoid_run: tuple[InProcessRuntime, list[SimTruth]], stream: str) -> None:
    runtime, truth = avoid_run
    _client, goto = _goto_at_speed(runtime, truth, 3.3, 2.5)
    sim = runtime.run.sim
    if stream == "scan":  # the laser goes silent; the modules keep running
        sim._publish_scan = lambda stamp: None
    else:
        sim._publish_sonars = lambda stamp: 0
    dropped = runtime.time
    runtime.run_until(goto.final, 10.0, "the final reply")
    reply = goto.final.result()
    topic = "/laser/segments" if stream == "scan" else "/us/segments"
    assert reply.report.name == "STALE_POSTER" and topic in reply.report.message
    began, speed, rest = braking(truth, dropped)
    # detection: Avoid's sensor_brake_age (0.3 s) on the age of the measures (the segments'
    # acquisition, not the re-expression Laser dates them with); plus the last scan's age at
    # the dropout (100 ms; the sonar's 50 ms), Avoid's period and the 50 ms between truth
    # samples: the 0.5 s. The goto ends once they are sensor_timeout (1 s) old.
    detection = 0.5
    assert began - dropped <= detection, (began - dropped, speed)
    assert rest - began <= speed / A_MAX + 0.15, (rest - began, speed)
    assert speed > 0.2 and truth[-1].collisions == 0
    runtime.run_for(1.0)
    assert abs(truth[-1].v) < REST and abs(truth[-1].w) < REST
    print(f"{stream} dropout: braking after {began - dropped:.2f} s from {speed:.2f} m/s, "
          f"at rest {rest - dropped:.2f} s after the dropout")


@pytest.mark.timeout(120)
def test_a_short_sensor_gap_brakes_the_robot_and_the_goto_carries_on(
        avoid_run: tuple[InProcessRuntime, list[SimTruth]]) -> None:
    """The laser falls silent for 0.7 s (a stalled process): Avoid brakes once the measures
    are sensor_brake_age old, holds the robot, and drives on to the goal when scans return
    before sensor_timeout."""
    runtime, truth = avoid_run
    avoid = runtime.modules["avoid"]
    _client, goto = _goto_at_speed(runtime, truth, 2.5, 2.5)  # 1.3 m short of the east wall
    dropped = runtime.sensor_gap("scan", 0.7)
    resumed = runtime.time
    runtime.run_until(goto.final, 20.0, "the goto's reply")
    reply = goto.final.result()
    assert reply.report.name == "OK", reply.report
    during = [t for t in truth if dropped <= stamp_of(t) <= resumed + 0.1]
    speed = abs(during[0].v)
    # braking began within 0.5 s and went on at the deceleration limit until the scans came
    slowest = min(abs(t.v) for t in during)
    assert slowest <= speed - A_MAX * (resumed - dropped - 0.5) + 0.05, (speed, slowest)
    assert avoid.driver.sensor_waits == 1 and truth[-1].collisions == 0
    # the goal is the control point's, 0.3 m ahead of the axle; it went on after the gap
    assert truth[-1].x - during[-1].x > 0.3 and abs(truth[-1].x + 0.3 - 2.5) < 0.1


@pytest.mark.timeout(120)
@pytest.mark.parametrize("streams", [("scan",), ("sonar",), ("scan", "sonar")])
def test_a_nan_storm_is_counted_and_the_robot_stops_short_of_the_obstacle(
        avoid_run: tuple[InProcessRuntime, list[SimTruth]], streams: tuple[str, ...]) -> None:
    """Every beam and echo NaN while Avoid drives at the unknown box 3 m ahead: the modules
    count each rejected reading, end the goto with STALE_POSTER, and the robot stops clear of
    the box; when the sensors recover, the suite serves again. (Before Laser rejected NaN
    scans, an all-NaN scan was segmented into an empty, fresh picture: with the laser alone
    failing, Avoid drove into the box.)"""
    runtime, truth = avoid_run
    laser, us = runtime.modules["laser"], runtime.modules["us"]
    client, goto = _goto_at_speed(runtime, truth, 5.0, 2.5)  # behind the box at x = 4.2
    sim = runtime.run.sim.sim
    scan, fire = sim.scan, sim.fire_sonars
    sent = {"scans": 0, "echos": 0}

    def nan_scan() -> np.ndarray:
        sent["scans"] += 1
        return np.full_like(scan(), np.nan)

    def nan_sonars() -> Any:
        reading = fire()
        sent["echos"] += int(np.count_nonzero(reading.fired))
        return dataclasses.replace(reading, ranges=np.full_like(reading.ranges, np.nan))

    if "scan" in streams:
        sim.scan = nan_scan
    if "sonar" in streams:
        sim.fire_sonars = nan_sonars
    scans0, echos0 = laser.scans_rejected, us.buffer.rejected
    stormed = runtime.time
    runtime.run_until(goto.final, 10.0, "the final reply")
    reply = goto.final.result()
    assert reply.report.name == "STALE_POSTER", reply.report
    stale = {"scan": "/laser/segments", "sonar": "/us/segments"}  # the first one to age ends it
    assert any(stale[stream] in reply.report.message for stream in streams), reply.report
    began, speed, rest = braking(truth, stormed)
    runtime.run_for(2.0)  # the storm goes on
    assert laser.scans_rejected - scans0 == sent["scans"]
    assert us.buffer.rejected - echos0 == sent["echos"]
    assert ("scan" in streams) is (sent["scans"] > 0)
    assert ("sonar" in streams) is (sent["echos"] > 0)
    assert abs(truth[-1].v) < REST and truth[-1].collisions == 0
    assert min(t.clearance for t in truth) > 0.3
    assert rest - began <= speed / A_MAX + 0.15
    print(f"NaN storm {'+'.join(streams)}: {sent['scans']} scans, {sent['echos']} echos "
          f"rejected; braking after {began - stormed:.2f} s from {speed:.2f} m/s, at rest "
          f"{rest - stormed:.2f} s after; clearance >= {min(t.clearance for t in truth):.2f} m")
    # the storm ends: the same modules (no restart) serve a new goto
    sim.scan, sim.fire_sonars = scan, fire
    runtime.run_for(1.0)
    back = client.send("goto", AvoidGoto, x=1.5, y=2.5)
    runtime.run_until(back.final, 30.0, "the goto back")
    assert back.final.result().report.name == "OK", back.final.result().report
    assert truth[-1].collisions == 0


# ---------------------------------------------------------------- the clock jumps back
class LoopingPlayer:
    """What ``hilare replay --loop --clock`` does to the modules, on the wall clock: /clock
    advances 10 ms every 10 ms, /odom follows the commands of /cmd_vel, and :meth:`loop_back`
    starts the clock over at an earlier time."""

    def __init__(self, harness: Any, start: float) -> None:
        from geometry_msgs.msg import Twist
        from nav_msgs.msg import Odometry
        from rclpy.clock import Clock, ClockType
        from rclpy.parameter import Parameter
        from rclpy.qos import QoSProfile
        from rosgraph_msgs.msg import Clock as ClockMsg

        self.node = harness.node("player", parameter_overrides=[
            Parameter("use_sim_time", value=True)])
        self.clock_msg, self.odom_msg = ClockMsg, Odometry
        self.clock_pub = self.node.create_publisher(ClockMsg, "/clock", QoSProfile(depth=10))
        self.odom_pub = self.node.create_publisher(Odometry, "/odom", STREAM_QOS)
        self.commands: list[tuple[float, float]] = []  # (player time, v)
        self.node.create_subscription(Twist, "/cmd_vel", self._on_cmd, QoSProfile(depth=10))
        self.t, self.x, self.v = start, 0.0, 0.0
        self.odometry = True
        self.node.create_timer(0.01, self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _on_cmd(self, msg: Any) -> None:
        self.commands.append((self.t, msg.linear.x))
        self.v = msg.linear.x

    def _tick(self) -> None:
        from hilare.genom.conversions import seconds_to_time_msg

        self.t += 0.01
        self.clock_pub.publish(self.clock_msg(clock=seconds_to_time_msg(self.t)))
        if self.odometry:
            self.x += self.v * 0.01
            odom = self.odom_msg()
            odom.header.stamp = seconds_to_time_msg(self.t)
            odom.pose.pose.position.x = self.x
            odom.pose.pose.orientation.w = 1.0
            odom.twist.twist.linear.x = self.v
            self.odom_pub.publish(odom)

    def loop_back(self, to: float, odometry: bool) -> None:
        self.t, self.odometry = to, odometry


@pytest.mark.timeout(120)
def test_a_backward_clock_jump_stops_a_motion_on_old_data_and_the_module_serves_again() -> None:
    """Loco drives at 0.4 m/s on a played clock at t = 100 s; the player loops back to
    t = 5 s. Without new odometry the robot must stop (the cached odometry, dated 95 s in
    the future, is not fresh); when odometry of the new loop comes, Loco takes it (not as
    out of order), its task keeps its period, and it serves a new motion.

    Before the fix in :class:`hilare.genom.poster.PosterReader`, the cached odometry had an
    age of -95 s, so it was fresh: Loco kept commanding 0.4 m/s after the jump; and a message
    of the old loop delivered just after the jump took the reset cache, so every odometry
    of the new loop was rejected as out of order."""
    from rclpy.parameter import Parameter

    from hilare.loco.node import LocoModule
    from hilare.testing import RosHarness
    from hilare_msgs.action import LocoMotion
    from hilare_msgs.msg import ControlPoster, RobotPosition

    harness = RosHarness()
    try:
        loco = harness.add(LocoModule(context=harness.context, parameter_overrides=[
            Parameter("use_sim_time", value=True)]))
        player = LoopingPlayer(harness, start=100.0)
        client = ModuleClient(player.node, "loco")
        position = client.reader("position", RobotPosition)
        control = client.reader("control", ControlPoster)
        client.action_client("move", LocoMotion)
        harness.wait(client.servers_ready, 10.0, "the loco servers")
        harness.wait(lambda: position.value is not None, 10.0, "a /loco/position")
        move = client.send("move", LocoMotion, distance=20.0)
        harness.wait(lambda: player.v >= 0.4 - 1e-9, 10.0, "the robot at full speed")
        timing = loco.task_timing("control")
        missed, rejected = timing.missed_periods, loco.odom.rejected

        sent = len(player.commands)
        player.loop_back(5.0, odometry=False)
        harness.wait(move.final, 5.0, "the end of the move")
        reply = move.final.result()
        assert reply.report.name == "STALE_POSTER" and "/odom" in reply.report.message
        moving = [t for t, v in player.commands[sent:] if abs(v) > 0.0]
        assert player.commands[sent:] and player.commands[-1][1] == 0.0
        assert not moving or max(moving) < 5.0 + 2 * loco.config.period, moving[-3:]
        print(f"clock jump 100 -> 5 s: last non-zero command "
              f"{(max(moving) - 5.0) if moving else 0.0:.3f} s after the jump")

        steps = timing.steps
        player.odometry = True  # the new loop's odometry
        harness.wait(lambda: position.value is not None and stamp_of(position.value) < 50.0,
                     5.0, "a /loco/position of the new loop")
        harness.wait(lambda: timing.steps >= steps + 20, 5.0, "20 more control periods")
        assert loco.odom.rejected == rejected  # nothing taken for out of order
        assert timing.missed_periods - missed <= 2  # the jump is not counted as missed periods
        harness.wait(lambda: control.value is not None and stamp_of(control.value) < 50.0,
                     35.0, "a control poster of the new loop")
        again = client.send("move", LocoMotion, distance=0.2)
        harness.wait(again.final, 10.0, "a move in the new loop")
        assert again.final.result().report.name == "OK", again.final.result().report
        assert again.final.result().result.travelled == pytest.approx(0.2, abs=0.01)
    finally:
        harness.close()


@pytest.mark.timeout(60)
def test_a_poster_value_from_before_a_backward_jump_is_stale_and_gives_way() -> None:
    """The reader's side of the replay loop, deterministically: a value dated 100 s is not
    fresh once the clock reads 5 s, and neither is one of the old loop delivered after the
    jump; the first value of the new loop replaces it (not rejected as out of order)."""
    from rclpy.clock import ROSClock
    from rclpy.parameter import Parameter
    from rclpy.time import Time
    from rclpy.time_source import TimeSource
    from rosgraph_msgs.msg import Clock as ClockMsg

    from hilare.genom.conversions import seconds_to_time_msg
    from hilare.genom.poster import PosterWriter
    from hilare.testing import RosHarness
    from hilare_msgs.msg import CounterState

    harness = RosHarness()
    try:
        node = harness.node("reader", parameter_overrides=[
            Parameter("use_sim_time", value=True)])
        source = TimeSource()
        source.ros_time_is_active = True
        clock = node.get_clock()
        assert isinstance(clock, ROSClock)
        source.attach_clock(clock)

        def set_clock(t: float) -> None:
            source.clock_callback(ClockMsg(clock=seconds_to_time_msg(t)))

        def at(t: float) -> Time:
            return Time(nanoseconds=round(t * 1e9), clock_type=node.get_clock().clock_type)

        writer = PosterWriter(node, "/test/looped", CounterState)
        reader = PosterReader(node, "/test/looped", CounterState)
        set_clock(100.0)
        writer.write(CounterState(value=1), stamp=at(100.0))
        harness.wait(lambda: reader.received == 1, what="the first value")
        assert reader.fresh(0.2) is not None
        set_clock(5.0)  # the loop starts over
        assert reader.is_stale(0.2) and math.isinf(reader.age())
        writer.write(CounterState(value=2), stamp=at(100.01))  # the old loop, late
        harness.wait(lambda: reader.received == 2, what="the late value")
        assert reader.fresh(0.2) is None
        writer.write(CounterState(value=3), stamp=at(5.01))  # the new loop
        harness.wait(lambda: reader.received == 3 or reader.rejected > 0, what="the new value")
        assert reader.rejected == 0 and reader.value is not None and reader.value.value == 3
        set_clock(5.05)
        assert reader.fresh(0.2) is not None and reader.age() == pytest.approx(0.04)
    finally:
        harness.close()


# ---------------------------------------------------------------- module processes killed
def popen_module(scenario: Scenario, name: str, domain: int) -> subprocess.Popen[str]:
    """Start module ``name`` in its own process as :class:`ProcessRuntime` does."""
    params = {"use_sim_time": True, **module_parameters(scenario, name)}
    command = [sys.executable, str(executable(name)), "--ros-args"]
    for key, value in params.items():
        command += ["-p", f"{key}:={str(value).lower() if isinstance(value, bool) else value}"]
    return subprocess.Popen(command, env={**os.environ, "ROS_DOMAIN_ID": str(domain)},
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)


def start_process(runtime: ProcessRuntime, scenario: Scenario, name: str) -> None:
    """(Re)start module ``name`` in the runtime's domain."""
    runtime.processes[name] = popen_module(scenario, name, runtime.domain_id)


def kill_process(runtime: ProcessRuntime, name: str) -> float:
    """SIGKILL node ``name`` (no clean shutdown: no last command, no final replies); returns
    the simulated time of the kill as the executive sees it."""
    process = runtime.processes.pop(name)
    killed = runtime.time
    process.kill()
    process.communicate(timeout=10.0)
    assert process.returncode == -signal.SIGKILL
    return killed


REALTIME_FACTOR = 0.5
"""Simulated time runs at half the wall clock: the machine's two cores are shared, and at 1x
and 2x stalls of the processes ended the goto with STALE_POSTER before any fault (load 6)."""
CHAIN = ["loco", "us", "laser", "avoid"]
START, GOAL = (1.0, 1.2), (5.0, 1.2)  # 4 m along the south wall, clear of the box
DETECTION = {  # [s] from the kill to the first braking command, by the modules' timeouts
    "loco": 0.25,   # the simulator's cmd_timeout: nobody commands the base any more
    "avoid": 0.3,   # Loco's track: /avoid/ref older than Avoid's reference_max_age
    "laser": 0.4,   # Avoid: measures older than sensor_brake_age (0.3 s), + a scan period
    "us": 0.35,     # Avoid: measures older than sensor_brake_age (0.3 s), + a US period
}
POSTERS = {"loco": ("/loco/position", RobotPosition), "laser": ("/laser/segments", Segments),
           "us": ("/us/segments", Segments)}
"""The poster whose freshness says that a restarted module is back."""
PROCESS_SLACK = 0.3
"""[s] the period of the module that wrote the poster last (50 ms), of the one that detects
its age (50 ms), of Loco (25 ms), and the executive's view of /clock at the kill, which lags
under load (0.55 s measured once for Avoid's 0.3 s at load 5 on the two cores)."""


def send_goto(runtime: ProcessRuntime, avoid: ModuleClient, truth: list[SimTruth]) -> Any:
    """A goto to GOAL once Avoid has its inputs. A process's readers match the others'
    writers in their own time: under load, a goto sent when the executive saw every poster
    fresh still ended at once with '/laser/segments never received' (or, after Laser's
    restart, '4.60 s old': the dead Laser's last value); a goto that ends STALE_POSTER before
    the robot moved is sent again (at most 3 times), any other end is returned."""
    for _attempt in range(3):
        goto = avoid.send("goto", AvoidGoto, x=GOAL[0], y=GOAL[1])
        runtime.run_until(lambda g=goto: g.final.done() or bool(g.feedback), 10.0,
                          "the goto under way")
        runtime.run_for(0.5)
        reply = goto.final.result() if goto.final.done() else None
        if not (reply is not None and reply.report.name == "STALE_POSTER"
                and reply.result.travelled < 0.01):
            return goto
        runtime.run_for(1.0)
    return goto


@pytest.mark.scenario
@pytest.mark.timeout(300)
# US used to kill the simulator: its /sonar writer was keep-all, the dead reader never
# acknowledged, the history filled and publish() raised (hilare_sim/node.py SONAR_QOS)
@pytest.mark.parametrize("victim", CHAIN)
def test_a_killed_module_process_stops_the_robot_and_a_restart_resumes_the_mission(
        victim: str) -> None:
    """Avoid drives the robot to a goal 4 m ahead, each node in its own process; ``victim``
    is SIGKILLed at speed. The robot brakes once the fault is detected and comes to rest at
    the deceleration limit; the other modules still answer requests; the module restarted,
    a new goto reaches the goal."""
    scenario = load_scenario({
        "name": f"kill_{victim}", "world": "empty_room",
        "start": {"x": START[0], "y": START[1]},
        "modules": CHAIN, "script": [{"sleep": 1.0}]})
    runtime = ProcessRuntime(scenario, realtime_factor=REALTIME_FACTOR)
    try:
        truth: list[SimTruth] = []
        PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=truth.append,
                     qos=STREAM_QOS)
        avoid = ModuleClient(runtime.executive, "avoid")
        avoid.action_client("goto", AvoidGoto)
        survivors = {name: ModuleClient(runtime.executive, name) for name in CHAIN
                     if name != victim}
        for client in survivors.values():
            client.service_client("abort", Abort)
        runtime.wait_wall(lambda: avoid.servers_ready() and all(
            c.servers_ready() for c in survivors.values()), 60.0, "the servers")
        inputs = [PosterReader(runtime.executive, topic, msg_type)
                  for topic, msg_type in POSTERS.values()]
        runtime.run_until(lambda: all(p.age() < 0.3 for p in inputs), 30.0, "Avoid's inputs")
        runtime.run_for(1.0)  # Avoid's own readers match too
        goto = send_goto(runtime, avoid, truth)
        runtime.run_until(lambda: goto.final.done() or truth[-1].v > 0.3, 20.0,
                          "the robot at speed")
        assert not goto.final.done(), goto.final.result().report
        killed = kill_process(runtime, victim)
        runtime.run_until(lambda: abs(truth[-1].v) < REST and stamp_of(truth[-1]) > killed,
                          10.0, "the robot at rest")
        began, speed, rest = braking(truth, killed)
        assert began - killed <= DETECTION[victim] + PROCESS_SLACK, (began - killed, speed)
        assert rest - began <= speed / A_MAX + 0.15, (rest - began, speed)
        # Avoid abandons the goto cleanly; a dead Avoid cannot reply, its client says so
        runtime.run_until(goto.final, 5.0, "the goto's final reply")
        expected = "MODULE_LOST" if victim == "avoid" else "STALE_POSTER"
        assert goto.final.result().report.name == expected, goto.final.result().report
        # the others keep serving: every survivor answers a control request
        for name, client in survivors.items():
            answer = client.call("abort", Abort, activity_id=-1)
            runtime.run_until(answer, 5.0, f"{name}'s abort reply")
            assert answer.result().report.name == "OK", (name, answer.result().report)
        here = truth[-1]
        runtime.run_for(1.0)
        assert math.dist((here.x, here.y), (truth[-1].x, truth[-1].y)) < 0.005
        assert truth[-1].collisions == 0

        start_process(runtime, scenario, victim)
        # the dead process's endpoints linger in discovery (SIGKILL says no goodbye), so a
        # client may see "its" servers ready before the new process is up: wait for the new
        # process's control poster (written at its first period) instead
        control = PosterReader(runtime.executive, f"/{victim}/control", ControlPoster)
        runtime.wait_wall(lambda: control.value is not None, 60.0, f"/{victim}/control")
        fresh = ModuleClient(runtime.executive, "avoid")
        fresh.action_client("goto", AvoidGoto)
        runtime.wait_wall(fresh.servers_ready, 60.0, "the avoid servers")
        if victim in POSTERS:
            poster = PosterReader(runtime.executive, POSTERS[victim][0], POSTERS[victim][1])
            runtime.wait_wall(lambda: poster.age() < 0.3, 60.0, f"a fresh {poster.topic}")
        again = send_goto(runtime, fresh, truth)
        runtime.run_until(again.final, 30.0, "the resumed goto")
        reply = again.final.result()
        assert reply.report.name == "OK", reply.report
        assert math.dist((truth[-1].x, truth[-1].y), GOAL) < 0.5
        assert truth[-1].collisions == 0
        print(f"kill {victim}: braking after {began - killed:.2f} s from {speed:.2f} m/s, "
              f"at rest {rest - killed:.2f} s after the kill")
    finally:
        runtime.close()


# ---------------------------------------------------------------- a flood of requests
@pytest.mark.timeout(240)  # about 13 s of wall time
def test_a_request_flood_leaves_locos_period_and_motion_intact() -> None:
    """100 control requests a second for 3 s to Loco in its own process while it drives a
    1 m move (two valid set_speed_limits for one invalid one): every request is answered
    with the right report, the control poster counts them all (received, rejected), the
    control task keeps its 25 ms period on simulated time (wake-ups plus missed periods
    cover the window, few missed), its timing figures (overruns, durations) are consistent,
    and the move ends OK at the unchanged speed limit."""
    from hilare_msgs.action import LocoMotion
    from hilare_msgs.srv import LocoSetSpeedLimits

    scenario = load_scenario({
        "name": "flood", "world": "empty_room", "start": {"x": 1.5, "y": 2.5},
        "modules": ["loco"], "script": [{"sleep": 1.0}]})
    runtime = ProcessRuntime(scenario, realtime_factor=REALTIME_FACTOR)
    try:
        truth: list[SimTruth] = []
        PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=truth.append,
                     qos=STREAM_QOS)
        loco = ModuleClient(runtime.executive, "loco")
        controls: list[ControlPoster] = []
        PosterReader(runtime.executive, "/loco/control", ControlPoster,
                     on_update=controls.append)
        position = loco.reader("position", RobotPosition)
        loco.action_client("move", LocoMotion)
        loco.service_client("set_speed_limits", LocoSetSpeedLimits)
        runtime.wait_wall(loco.servers_ready, 60.0, "the loco servers")
        runtime.run_until(lambda: position.age() < 0.1 and bool(controls), 30.0,
                          "Loco under way")
        ceiling = dict(v_max=0.4, w_max=0.8, a_max=0.3, alpha_max=0.6)  # profiles/hilare2
        warmup = loco.call("set_speed_limits", LocoSetSpeedLimits, **ceiling)
        runtime.run_until(warmup, 10.0, "a first reply")
        runtime.run_for(0.2)
        before = controls[-1]
        move = loco.send("move", LocoMotion, distance=1.0)
        runtime.run_until(lambda: truth[-1].v > 0.1, 10.0, "the move under way")

        calls: list[tuple[bool, Any]] = []
        began = time.monotonic()
        next_send = began
        while time.monotonic() < began + 3.0:  # wall time: what the process lives through
            runtime.harness.executor.spin_once(timeout_sec=0.002)
            if time.monotonic() >= next_send:
                next_send += 0.01
                valid = len(calls) % 3 != 2
                limits = ceiling if valid else {**ceiling, "v_max": 2.0}
                calls.append((valid, loco.call("set_speed_limits", LocoSetSpeedLimits,
                                               **limits)))
        for _valid, call in calls:
            runtime.run_until(call, 20.0, "every reply")
        assert len(calls) >= 250
        names = [(valid, call.result().report.name) for valid, call in calls]
        assert all(name == ("OK" if valid else "INVALID_PARAMETER") for valid, name in names)
        invalid = sum(1 for valid, _ in names if not valid)
        sent = len(calls) + 1  # and the move
        runtime.run_until(lambda: controls[-1].requests_received
                          >= before.requests_received + sent, 10.0,
                          "the control poster of the last request")
        after = controls[-1]
        assert after.requests_received - before.requests_received == sent
        assert after.requests_rejected - before.requests_rejected == invalid

        (task0,), (task1,) = before.tasks, after.tasks
        window = stamp_of(after) - stamp_of(before)
        steps = task1.steps - task0.steps
        missed = task1.missed_periods - task0.missed_periods
        overruns = task1.overruns - task0.overruns
        nominal = window / task1.period
        assert task1.period == pytest.approx(0.025)
        assert steps + missed >= 0.9 * nominal, (steps, missed, nominal)
        assert missed <= 0.1 * nominal, (steps, missed, nominal)
        assert 0 <= overruns <= steps
        assert 0.0 < task1.mean_duration <= task1.max_duration
        runtime.run_until(move.final, 20.0, "the end of the move")
        reply = move.final.result()
        assert reply.report.name == "OK" and reply.result.travelled == pytest.approx(1.0,
                                                                                     abs=0.01)
        assert max(t.v for t in truth) <= 0.4 + 1e-6 and truth[-1].collisions == 0
        print(f"flood: {len(calls)} requests in 3 s of wall time, "
              f"{window:.2f} s sim: {steps} steps + {missed} missed of {nominal:.0f} "
              f"periods, {overruns} overruns, max step {task1.max_duration * 1e3:.1f} ms")
    finally:
        runtime.close()


# ---------------------------------------------------------------- started before the simulator
@pytest.mark.scenario
@pytest.mark.timeout(240)
def test_modules_started_before_the_simulator_wait_and_then_serve(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """Loco, US, Laser and Avoid run for 5 s of wall time with no simulator: they stay up,
    write no sensor or position poster (nothing to date them with), and answer control
    requests; then the simulator starts and an Avoid goto reaches its goal."""
    from hilare.testing import RosHarness, fresh_domain_id
    from hilare_msgs.srv import LocoSetSpeedLimits

    scenario = load_scenario({
        "name": "before_the_simulator", "world": "empty_room",
        "start": {"x": START[0], "y": START[1]}, "modules": [], "script": [{"sleep": 1.0}]})
    domain = fresh_domain_id()
    early = {name: popen_module(scenario, name, domain) for name in CHAIN}
    runtime: Any = None
    try:
        observer = RosHarness(domain_id=domain)
        try:
            node = observer.node("observer")
            posters = [PosterReader(node, topic, msg_type) for topic, msg_type in POSTERS.values()]
            loco = ModuleClient(node, "loco")
            loco.service_client("set_speed_limits", LocoSetSpeedLimits)
            observer.wait(lambda: {"loco", "us", "laser", "avoid"} <= set(node.get_node_names())
                          and loco.servers_ready(), 60.0, "the modules in the graph")
            served = observer.result(loco.call(
                "set_speed_limits", LocoSetSpeedLimits, v_max=0.3, w_max=0.8, a_max=0.3,
                alpha_max=0.6), 20.0, "a control reply without a simulator")
            assert served.report.name == "OK"
            deadline = time.monotonic() + 5.0
            while time.monotonic() < deadline:
                observer.executor.spin_once(timeout_sec=0.05)
            assert all(p.poll() is None for p in early.values())
            assert all(p.received == 0 for p in posters), [p.topic for p in posters if p.received]
        finally:
            observer.close()
        monkeypatch.setattr("hilare_sim.processes.fresh_domain_id", lambda: domain)
        runtime = ProcessRuntime(scenario, realtime_factor=REALTIME_FACTOR)  # the simulator
        runtime.processes.update(early)
        truth: list[SimTruth] = []
        PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=truth.append,
                     qos=STREAM_QOS)
        inputs = [PosterReader(runtime.executive, topic, msg_type)
                  for topic, msg_type in POSTERS.values()]
        runtime.run_until(lambda: all(p.age() < 0.3 for p in inputs), 30.0, "Avoid's inputs")
        avoid = ModuleClient(runtime.executive, "avoid")
        avoid.action_client("goto", AvoidGoto)
        runtime.wait_wall(avoid.servers_ready, 60.0, "the avoid servers")
        goto = send_goto(runtime, avoid, truth)
        runtime.run_until(goto.final, 40.0, "the goto")
        assert goto.final.result().report.name == "OK", goto.final.result().report
        assert math.dist((truth[-1].x, truth[-1].y), GOAL) < 0.5
        assert max(t.v for t in truth) <= 0.3 + 1e-6  # the limits set before the simulator
        assert truth[-1].collisions == 0
    finally:
        if runtime is not None:
            runtime.close()
        for process in early.values():
            if process.poll() is None:
                process.kill()
                process.communicate()


def _path_msg(points: list[tuple[float, float]]) -> Any:
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path as PathMsg

    msg = PathMsg()
    for x, y in points:
        stamped = PoseStamped()
        stamped.pose.position.x, stamped.pose.position.y = x, y
        msg.poses.append(stamped)
    return msg


def _mission(commander: str, here: tuple[float, float],
             goal: tuple[float, float]) -> tuple[str, Any, dict[str, Any]]:
    """(request, action type, goal fields) of a mission from ``here`` to ``goal``."""
    from hilare_msgs.action import BandRun, PiloExecute, SbcMove
    from hilare_msgs.msg import SbcMoveLeg

    if commander == "pilo":
        return "execute", PiloExecute, {"path": _path_msg([here, goal]), "avoidance": True}
    if commander == "band":
        return "run", BandRun, {"path": _path_msg([here, goal])}
    return "move", SbcMove, {"legs": [SbcMoveLeg(length=goal[0] - here[0])]}


COMMANDERS = {"pilo": ["loco", "us", "laser", "avoid", "pilo"],
              "band": ["loco", "us", "laser", "band"], "sbc": ["loco", "us", "laser", "sbc"]}
BAND_WORLD = str(Path(__file__).resolve().parents[1] / "hilare_band" / "scenarios" / "worlds"
                 / "long_room_box.yaml")
TRIPS = {"band": (BAND_WORLD, (2.0, 3.0), (6.0, 3.0))}
"""Band's bubbles need 0.566 m of free radius, which the empty room's start lacks (0.38 m):
Band goes along its own test room (tests/test_band_node.py)."""


@pytest.mark.scenario
@pytest.mark.timeout(300)
@pytest.mark.parametrize("commander", sorted(COMMANDERS))
def test_a_killed_commander_stops_the_robot_and_its_restart_finishes_the_mission(
        commander: str) -> None:
    """The module that commands the motion (Pilo through Avoid, Band, SBC, each asking Loco
    to track its reference poster) is SIGKILLed at speed: Loco's track sees its reference
    age and brakes; Loco still answers; restarted, the commander takes the robot from where
    it stopped to the goal."""
    modules = COMMANDERS[commander]
    world, start, goal_xy = TRIPS.get(commander, ("empty_room", START, GOAL))
    scenario = load_scenario({
        "name": f"kill_{commander}", "world": world,
        "start": {"x": start[0], "y": start[1]}, "modules": modules,
        "script": [{"sleep": 1.0}]})
    runtime = ProcessRuntime(scenario, realtime_factor=REALTIME_FACTOR)
    try:
        truth: list[SimTruth] = []
        PosterReader(runtime.executive, "/sim/truth", SimTruth, on_update=truth.append,
                     qos=STREAM_QOS)
        client = ModuleClient(runtime.executive, commander)
        request, action_type, goal = _mission(commander, start, goal_xy)
        client.action_client(request, action_type)
        loco = ModuleClient(runtime.executive, "loco")
        loco.service_client("abort", Abort)
        runtime.wait_wall(lambda: client.servers_ready() and loco.servers_ready(), 60.0,
                          "the servers")
        inputs = [PosterReader(runtime.executive, topic, msg_type)
                  for topic, msg_type in POSTERS.values()]
        runtime.run_until(lambda: all(p.age() < 0.3 for p in inputs), 30.0, "the posters")
        runtime.run_for(1.0)
        mission = client.send(request, action_type, **goal)
        runtime.run_until(lambda: mission.final.done() or truth[-1].v > 0.25, 30.0,
                          "the robot at speed")
        assert not mission.final.done(), mission.final.result().report
        killed = kill_process(runtime, commander)
        runtime.run_until(lambda: abs(truth[-1].v) < REST and stamp_of(truth[-1]) > killed,
                          10.0, "the robot at rest")
        began, speed, rest = braking(truth, killed)
        assert began - killed <= 0.3 + PROCESS_SLACK, (began - killed, speed)
        assert rest - began <= speed / A_MAX + 0.15, (rest - began, speed)
        runtime.run_until(mission.final, 5.0, "the mission's reply for the dead commander")
        assert mission.final.result().report.name == "MODULE_LOST", mission.final.result()
        answer = loco.call("abort", Abort, activity_id=-1)
        runtime.run_until(answer, 5.0, "Loco's abort reply")
        assert answer.result().report.name == "OK"

        start_process(runtime, scenario, commander)
        control = PosterReader(runtime.executive, f"/{commander}/control", ControlPoster)
        runtime.wait_wall(lambda: control.value is not None, 60.0, f"/{commander}/control")
        fresh = ModuleClient(runtime.executive, commander)
        fresh.action_client(request, action_type)
        runtime.wait_wall(fresh.servers_ready, 60.0, f"the {commander} servers")
        runtime.run_for(1.0)
        here = (truth[-1].x, truth[-1].y)
        request, action_type, goal = _mission(commander, here, goal_xy)
        again = fresh.send(request, action_type, **goal)
        runtime.run_until(again.final, 60.0, "the resumed mission")
        assert again.final.result().report.name == "OK", again.final.result().report
        assert math.dist((truth[-1].x, truth[-1].y), goal_xy) < 0.5
        assert truth[-1].collisions == 0
        print(f"kill {commander}: braking after {began - killed:.2f} s from {speed:.2f} m/s, "
              f"at rest {rest - killed:.2f} s after the kill")
    finally:
        runtime.close()

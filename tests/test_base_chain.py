"""The simulator with Loco, US and Laser in one process: the base chain of the suite."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
import pytest

from hilare.genom.client import ModuleClient
from hilare.genom.poster import STREAM_QOS, PosterReader
from hilare.laser.node import LaserModule
from hilare.loco.node import LocoModule
from hilare.us.node import UsModule
from hilare_msgs.action import LocoMotion
from hilare_msgs.msg import RobotPosition, Segments, SimTruth, UsEchos
from hilare_sim.inprocess import InProcessSim, wait_discovery


@pytest.fixture
def run() -> Iterator[InProcessSim]:
    sim = InProcessSim(world="empty_room", start_x=1.5, start_y=2.5, start_theta=0.0)
    sim.loco = sim.add(LocoModule)
    sim.us = sim.add(UsModule)
    sim.laser = sim.add(LaserModule)
    yield sim
    sim.close()


def test_move_turn_arc_in_an_empty_room_odometry_matches_truth(run: InProcessSim) -> None:
    loco = ModuleClient(run.executive, "loco")
    truth: list[SimTruth] = []
    PosterReader(run.executive, "/sim/truth", SimTruth, on_update=truth.append, qos=STREAM_QOS)
    position = loco.reader("position", RobotPosition)
    loco.action_client("move", LocoMotion)
    wait_discovery(run, lambda: loco.action_client("move", LocoMotion).server_is_ready())
    run.run_until(lambda: position.value is not None, 2.0, "a /loco/position")

    move = loco.send("move", LocoMotion, distance=1.0)
    run.run_until(move.final, 20.0, "the end of the move")
    reply = move.final.result()
    assert reply.ok, reply.report
    assert reply.result.travelled == pytest.approx(1.0, abs=0.01)

    turn = loco.send("turn", LocoMotion, angle=math.pi / 2)
    run.run_until(turn.final, 20.0, "the end of the turn")
    assert turn.final.result().ok

    run.run_for(0.2)
    last = truth[-1]
    assert (last.x, last.y) == pytest.approx((2.5, 2.5), abs=0.02)
    assert last.theta == pytest.approx(math.pi / 2, abs=0.02)
    odo = position.value
    assert (odo.x, odo.y, odo.theta) == pytest.approx((last.x, last.y, last.theta), abs=1e-3)
    assert not any(t.collision for t in truth) and last.collisions == 0


def test_sonar_and_laser_posters_see_the_walls(run: InProcessSim) -> None:
    echos = PosterReader(run.executive, "/us/echos", UsEchos)
    us_segments = PosterReader(run.executive, "/us/segments", Segments)
    laser_segments = PosterReader(run.executive, "/laser/segments", Segments)
    run.run_until(lambda: None not in (echos.value, us_segments.value, laser_segments.value),
                  2.0, "sensor posters")
    run.run_for(0.3)
    e = echos.value
    ranges = np.asarray(e.ranges)
    assert ranges.shape == (32,) and np.asarray(e.fired).all()
    # robot at (1.5, 2.5) heading +x in a 6 x 5 room: rear face 1.5 - 0.45 = 1.05 m from the
    # west wall; left and right faces 2.5 - 0.375 = 2.125 m from the walls
    rear = ranges[10:18]
    assert np.all(np.abs(rear - 1.05) < 0.15), rear
    assert e.robot.x == pytest.approx(1.5, abs=1e-6)
    labels = {s.label for s in us_segments.value.segments}
    assert "rear" in labels
    rear_segment = next(s for s in us_segments.value.segments if s.label == "rear")
    assert rear_segment.distance == pytest.approx(1.5, abs=0.15)  # from the axis centre
    # the laser sees the east wall (x = 6) at 6 - 1.5 = 4.5 m, and the unknown box
    laser = laser_segments.value
    assert laser.segments, "no laser segment"
    xs = [max(s.x1, s.x2) for s in laser.segments]
    assert any(abs(x - 4.5) < 0.05 for x in xs), xs
    box_face = 4.2 - 0.3 - 1.5  # the box's west face in base_link
    assert any(abs(min(s.x1, s.x2) - box_face) < 0.05 for s in laser.segments)


def test_track_a_reference_poster_then_stop_when_it_goes_stale(run: InProcessSim) -> None:
    from hilare.genom.poster import PosterWriter
    from hilare_msgs.action import LocoTrack
    from hilare_msgs.msg import Reference

    loco = ModuleClient(run.executive, "loco")
    truth: list[SimTruth] = []
    PosterReader(run.executive, "/sim/truth", SimTruth, on_update=truth.append, qos=STREAM_QOS)
    ref_poster = PosterWriter(run.executive, "/test/ref", Reference)
    wait_discovery(run, lambda: loco.action_client("track", LocoTrack).server_is_ready())
    run.run_for(0.2)
    speed, t0 = 0.2, run.time

    def publish_reference() -> None:
        t = run.time - t0
        ref_poster.write(Reference(x=1.5 + speed * t, y=2.5, theta=0.0, v=speed, w=0.0,
                                   pose_valid=True), stamp=run.sim.sim_time())

    publish_reference()
    track = loco.send("track", LocoTrack, poster="/test/ref", max_age=0.2)
    for _ in range(300):  # 3 s of reference at 0.2 m/s
        publish_reference()
        run.step()
    assert not track.final.done()
    moving = truth[-1]
    assert moving.v == pytest.approx(speed, abs=0.03)
    assert moving.x == pytest.approx(1.5 + speed * (run.time - t0), abs=0.08)
    # the reference stops coming: within max_age plus braking the robot is at rest
    run.run_until(track.final, 2.0, "the end of the track")
    reply = track.final.result()
    assert reply.report.name == "STALE_POSTER" and "/test/ref" in reply.report.message
    run.run_for(1.0)
    assert abs(truth[-1].v) < 1e-3 and truth[-1].collisions == 0


def test_bad_sensor_data_and_bad_requests_are_reported_not_fatal(run: InProcessSim) -> None:
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import LaserScan, Range

    from hilare.us.node import SONAR_QOS

    scan_pub = run.executive.create_publisher(LaserScan, "/scan", QoSProfile(depth=5))
    sonar_pub = run.executive.create_publisher(Range, "/sonar", SONAR_QOS)
    wait_discovery(run, lambda: scan_pub.get_subscription_count() > 0
                   and sonar_pub.get_subscription_count() > 0)
    bad_scan = LaserScan(angle_min=-1.0, angle_max=1.0, angle_increment=0.5,
                         range_min=0.1, range_max=8.0, ranges=[1.0] * 7)  # 5 expected
    scan_pub.publish(bad_scan)
    for frame, value in (("sonar_3", math.nan), ("sonar_99", 1.0), ("wheel", 1.0),
                         ("sonar_4", -2.0)):
        msg = Range(range=value)
        msg.header.frame_id = frame
        sonar_pub.publish(msg)
    run.run_until(lambda: run.laser.scans_rejected >= 1 and run.us.buffer.rejected >= 4, 2.0,
                  "the rejections")
    loco = ModuleClient(run.executive, "loco")
    bad_move = loco.send("move", LocoMotion, distance=math.nan)
    bad_arc = loco.send("arc", LocoMotion, angle=1.0, radius=0.0)
    run.run_until(lambda: bad_move.final.done() and bad_arc.final.done(), 5.0, "the refusals")
    assert bad_move.final.result().report.name == "INVALID_PARAMETER"
    assert "radius" in bad_arc.final.result().report.message
    # and everything still works
    good = loco.send("turn", LocoMotion, angle=0.5)
    run.run_until(good.final, 10.0, "a good turn")
    assert good.final.result().ok
    assert run.laser.scans_segmented > 0


def test_us_vir_sees_the_map_but_not_the_unknown_box(run: InProcessSim) -> None:
    from hilare.us_vir.node import UsVirModule
    from hilare_msgs.srv import UsVirObstacle, UsVirSetMode

    run.add(UsVirModule)
    real = PosterReader(run.executive, "/us/echos", UsEchos)
    virtual = PosterReader(run.executive, "/us_vir/echos", UsEchos)
    run.run_until(lambda: real.value is not None and virtual.value is not None, 2.0, "echos")
    run.run_for(0.2)
    front = [26, 27, 28, 29, 30, 31, 0, 1]  # sensors 27..32, 1, 2
    real_front = np.asarray(real.value.ranges)[front]
    virtual_front = np.asarray(virtual.value.ranges)[front]
    # the unknown box's west face is 4.2 - 0.3 - 1.5 - 0.45 = 1.95 m ahead of the front face
    assert np.any(np.abs(real_front - 1.95) < 0.1), real_front
    assert np.all(np.isinf(virtual_front)), virtual_front  # the east wall is beyond 4 m
    sides = np.asarray(virtual.value.ranges)[2:10]
    assert np.allclose(sides, 2.125, atol=0.01)  # the map's north wall, noise-free
    us_vir = ModuleClient(run.executive, "us_vir")
    added = us_vir.call("add_obstacle", UsVirObstacle, add=True, name="corridor",
                        x=[3.0, 3.0], y=[0.0, 5.0])
    run.run_until(added, 2.0, "add_obstacle reply")
    assert added.result().report.name == "OK"
    bitmap = us_vir.call("set_mode", UsVirSetMode, mode=UsVirSetMode.Request.BITMAP,
                         resolution=0.05)
    run.run_until(bitmap, 2.0, "set_mode reply")
    assert bitmap.result().report.name == "OK"
    run.run_for(0.2)
    virtual_front = np.asarray(virtual.value.ranges)[front]
    assert np.allclose(virtual_front, 1.05, atol=0.075), virtual_front  # 1.5 cells
    bad = us_vir.call("add_obstacle", UsVirObstacle, add=True, name="x", x=[1.0], y=[1.0, 2.0])
    run.run_until(bad, 2.0, "refusal")
    assert bad.result().report.name == "INVALID_PARAMETER"


def test_loco_speed_limits_and_set_position(run: InProcessSim) -> None:
    from hilare_msgs.srv import LocoSetPosition, LocoSetSpeedLimits

    loco = ModuleClient(run.executive, "loco")
    truth: list[SimTruth] = []
    PosterReader(run.executive, "/sim/truth", SimTruth, on_update=truth.append, qos=STREAM_QOS)
    position = loco.reader("position", RobotPosition)
    loco.service_client("set_speed_limits", LocoSetSpeedLimits)
    loco.service_client("set_position", LocoSetPosition)
    loco.action_client("move", LocoMotion)
    wait_discovery(run, loco.servers_ready)
    run.run_for(0.2)

    too_fast = loco.call("set_speed_limits", LocoSetSpeedLimits, v_max=2.0, w_max=0.5,
                         a_max=0.3, alpha_max=0.6)
    run.run_until(too_fast, 2.0, "refusal")
    assert too_fast.result().report.name == "INVALID_PARAMETER"
    assert "exceeds" in too_fast.result().report.message
    slow = loco.call("set_speed_limits", LocoSetSpeedLimits, v_max=0.15, w_max=0.5,
                     a_max=0.3, alpha_max=0.6)
    run.run_until(slow, 2.0, "acceptance")
    assert slow.result().report.name == "OK"
    move = loco.send("move", LocoMotion, distance=0.6)
    run.run_until(move.final, 20.0, "the slow move")
    assert move.final.result().ok
    assert max(t.v for t in truth) <= 0.15 + 1e-6

    reset = loco.call("set_position", LocoSetPosition, x=10.0, y=-2.0, theta=1.0)
    run.run_until(reset, 2.0, "set_position")
    assert reset.result().report.name == "OK"
    run.run_for(0.2)
    assert (position.value.x, position.value.y, position.value.theta) == pytest.approx(
        (10.0, -2.0, 1.0), abs=1e-3)  # the robot may still settle by a fraction of a mm
    bad = loco.call("set_position", LocoSetPosition, x=math.nan, y=0.0, theta=0.0)
    run.run_until(bad, 2.0, "refusal")
    assert bad.result().report.name == "INVALID_PARAMETER"


def test_loco_serves_a_fresh_velocity_reference_before_its_next_period(
        run: InProcessSim) -> None:
    """A reference arriving between Loco's periods is commanded at once (within the
    accelerations over the time since the last command), not at the next period."""
    from geometry_msgs.msg import Twist

    from hilare.genom.poster import PosterWriter
    from hilare_msgs.action import LocoTrack
    from hilare_msgs.msg import Reference

    loco = ModuleClient(run.executive, "loco")
    commands: list[tuple[float, float]] = []
    run.executive.create_subscription(
        Twist, "/cmd_vel", lambda m: commands.append((run.time, m.linear.x)), 10)
    ref_poster = PosterWriter(run.executive, "/test/vref", Reference)
    wait_discovery(run, lambda: loco.action_client("track", LocoTrack).server_is_ready())
    run.run_for(0.2)

    def command(v: float) -> None:
        ref_poster.write(Reference(v=v, w=0.0, pose_valid=False), stamp=run.sim.sim_time())

    command(0.0)
    track = loco.send("track", LocoTrack, poster="/test/vref", max_age=0.3)
    for k in range(100):  # 1 s at rest under the track, a reference every 50 ms as Avoid's
        if k % 5 == 0:
            command(0.0)
        run.step()
    assert not track.final.done()
    # a step after Loco's last command (its 25 ms timer fires 20 and 30 ms apart here)
    last = commands[-1][0]
    while run.time < last + 0.01 - 1e-9:
        run.step()
    assert commands[-1][0] == last
    before = len(commands)
    command(0.3)  # written between two of Loco's periods
    run.spin_idle()  # the same instant: no step, no timer due
    assert len(commands) == before + 1, "the reference was not commanded at once"
    served = commands[-1][1]
    a_max = run.loco.limits.a_max
    assert 0.0 < served <= a_max * (run.time - last) + 1e-9, (commands[-4:], run.time)

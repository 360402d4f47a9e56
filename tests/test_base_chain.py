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

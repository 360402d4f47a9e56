"""SBC_MOVE_TO_CONTACT in closed loop: digest §5.1 scenarios AC-1 to AC-6 (thesis §3.3.1)."""

import math

import numpy as np
import pytest
from sbc_scenarios import box, run, segment

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.contact import MoveToContact
from hilare_sbc.harness import HarnessResult
from hilare_sbc.status import ActionStatus, Direction

D_C, DELTA = 0.30, 0.05
RADIUS = 0.30


def clearance_ahead(result: HarnessResult, wall_x: float) -> float:
    """Body clearance to a wall x = wall_x straight ahead (disc robot)."""
    return wall_x - result.end_pose.x - RADIUS


@pytest.fixture(scope="module")
def ac1(disc: RobotProfile) -> HarnessResult:
    # the wall starts out of the 1 m saturation distance: the saturated branch is exercised
    return run(disc, [segment(5.0, -2.0, 5.0, 2.0)], [MoveToContact(6.0, D_C, DELTA)],
               Pose2D(0.0, 0.0, 0.0))


def test_ac1_stops_at_the_contact_distance_on_a_straight_line(ac1: HarnessResult) -> None:
    assert ac1.statuses == ["DONE"]
    assert abs(clearance_ahead(ac1, 5.0) - D_C) <= DELTA
    assert ac1.min_clearance >= D_C - DELTA  # no overshoot below d_c − Δd
    assert not ac1.collided
    assert np.max(np.abs(ac1.trace.w)) == 0.0  # j5: ω ≡ 0 with nothing beside the path
    assert np.max(np.abs(ac1.trace.y)) < 0.01


def test_ac1_speed_ramps_linearly_then_falls_nonlinearly(ac1: HarnessResult) -> None:
    v, dt = ac1.trace.v, 0.05
    accel = np.diff(v) / dt
    plateau = float(v.max())
    # saturated constant force → constant (bounded) acceleration: a straight ramp over most
    # of the speed-up
    ramp = accel[: int(np.argmax(v > 0.6 * plateau))]
    assert ramp.size >= 5
    assert ramp == pytest.approx(np.full(ramp.size, 0.3), abs=1e-6)
    assert 0.25 <= plateau <= 0.4
    # the slow-down follows the sensed distance: its deceleration is far from constant
    peak = int(np.argmax(v))
    slowing = accel[peak:][accel[peak:] < -1e-3]
    assert slowing.size > 20
    assert float(slowing.std()) > 0.3 * abs(float(slowing.mean()))


def test_ac2_nothing_ahead_stops_softly_after_the_maximum_travel(disc: RobotProfile) -> None:
    result = run(disc, [segment(12.0, -2.0, 12.0, 2.0)], [MoveToContact(1.0, D_C, DELTA)],
                 Pose2D(0.0, 0.0, 0.0))
    report = result.reports[0]
    assert report.status is ActionStatus.CONTACT_NOT_FOUND
    assert result.end_pose.x == pytest.approx(1.0, abs=0.1)  # L_max, give or take the tail
    assert float(np.max(np.abs(np.diff(result.trace.v)))) <= 0.3 * 0.05 + 1e-9  # no jolt


def test_ac3_blind_travel_ends_the_search(disc: RobotProfile) -> None:
    result = run(disc, [segment(-12.0, -2.0, -12.0, 2.0)],
                 [MoveToContact(2.0, D_C, DELTA, blind_travel=0.5)], Pose2D(0.0, 0.0, 0.0))
    assert result.reports[0].status is ActionStatus.CONTACT_NOT_FOUND
    assert result.reports[0].info["reason"] == "nothing perceived within L_blind"
    assert 0.5 <= result.end_pose.x <= 0.7


def test_max_distance_when_the_object_is_seen_but_too_far(disc: RobotProfile) -> None:
    result = run(disc, [segment(3.0, -2.0, 3.0, 2.0)], [MoveToContact(1.0, D_C, DELTA)],
                 Pose2D(0.0, 0.0, 0.0))
    assert result.reports[0].status is ActionStatus.MAX_DISTANCE
    assert result.end_pose.x < 1.2


def test_ac4_side_box_bends_the_path_without_collision(disc: RobotProfile) -> None:
    # a ±30° sector would hold the box corner at the start (bearing 15°): Ω is ±0.2 rad here
    result = run(disc, [segment(3.0, -2.0, 3.0, 2.0), box(1.5, 0.55, 0.4, 0.4)],
                 [MoveToContact(6.0, D_C, DELTA, sector_half_angle=0.2)], Pose2D(0.0, 0.0, 0.0))
    assert result.statuses == ["DONE"]
    assert not result.collided
    assert float(np.min(result.trace.y)) < -0.1  # j5 broken on purpose: bent away from the box
    assert abs(clearance_ahead(result, 3.0) - D_C) <= DELTA + 0.02
    assert abs(result.end_pose.theta) < 0.1


def test_ac5_oblique_wall_contact_at_the_shortest_distance(disc: RobotProfile) -> None:
    tilt = math.radians(30.0)
    d = np.array([math.sin(tilt), math.cos(tilt)])
    a, b = np.array([2.0, 0.0]) - 3.0 * d, np.array([2.0, 0.0]) + 3.0 * d
    result = run(disc, [segment(*a, *b)],
                 [MoveToContact(6.0, D_C, DELTA, sector_half_angle=math.radians(60.0))],
                 Pose2D(0.0, 0.0, 0.0))
    assert result.statuses == ["DONE"]
    normal = np.array([math.cos(tilt), -math.sin(tilt)])
    centre = np.array([result.end_pose.x, result.end_pose.y])
    shortest = abs(float((centre - np.array([2.0, 0.0])) @ normal)) - RADIUS
    assert abs(shortest - D_C) <= DELTA  # d_cx = d_c d_x/|d|: the oblique contact is right
    assert float(result.trace.x.max()) < 2.0 - (D_C + RADIUS) / math.cos(tilt) + 0.1


def test_ac6_backward_contact(disc: RobotProfile) -> None:
    result = run(disc, [segment(1.0, -2.0, 1.0, 2.0)],
                 [MoveToContact(3.0, D_C, DELTA, Direction.BACKWARD)], Pose2D(0.0, 0.0, math.pi))
    assert result.statuses == ["DONE"]
    assert float(np.max(result.trace.v)) <= 0.0  # never forward
    assert abs((1.0 - result.end_pose.x - RADIUS) - D_C) <= DELTA
    assert not result.collided


def test_sonar_only_contact(disc: RobotProfile) -> None:
    # the thesis' experiment (fig. 3.4) used the ultrasonic sensors only
    result = run(disc, [segment(3.0, -2.0, 3.0, 2.0)], [MoveToContact(4.0, D_C, DELTA)],
                 Pose2D(0.0, 0.0, 0.0), use_laser=False)
    assert result.statuses == ["DONE"]
    assert abs(clearance_ahead(result, 3.0) - D_C) <= DELTA

"""Mission LMS (thesis fig. 4.7, table 4.1) on the digest §5.3 synthetic room, in the harness."""

import math

import pytest

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.contact import MoveToContact
from hilare_sbc.free_space import Move, Turn
from hilare_sbc.harness import HarnessConfig, HarnessResult, circular_profile, run_plan, world_of
from hilare_sbc.parallelize import Parallelize
from hilare_sbc.status import ActionStatus, Direction, Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

ROOM = world_of([
    {"type": "polyline", "points": [[-2.5, 0], [-2.5, 3.5], [6.5, 3.5], [6.5, -4.5], [3.2, -4.5]]},
    {"type": "polygon", "points": [[-2.5, 0], [3.2, 0], [3.2, -4.5], [-2.5, -4.5]]},  # block K
    {"type": "box", "center": [-1.8, 2.6], "size": [0.8, 0.6]},  # "Hilare2-bis"
    {"type": "box", "center": [5.6, 2.8], "size": [0.8, 0.6]},  # "Junior"
])
START = Pose2D(0.312, 2.429, -3.131)  # the Goal pose of the go run
NOMINAL_END = (4.045, -2.003, -2.59)  # Init
RETURN = (Move.of((1.05, 0.64), (0.51, 0.87)),  # table 4.1, signs of digest §5.3
          MoveToContact(0.7, 0.15, 0.17, Direction.FORWARD),
          Parallelize(0.6, Side.RIGHT),
          WallFollow((OneWall(Side.RIGHT, 0.51, 2.86, 0.67,
                              Vertex(VertexType.CONVEX, math.pi / 2, VertexAction.END_FOLLOW)),)),
          Move.of((0.0, 0.43), (-0.90, 1.72), (-0.76, 1.13), (-0.93, 0.65)))
# the same route in free space only (LMS-a style), for the drift comparison
FREE = (RETURN[0], Move.of((0.0, 0.19)), Turn(math.pi / 2), Move.of((0.0, 3.2)), RETURN[4])
# 3 % odometric scale error and 1°/m heading drift: (e_r − e_l)/E = 0.01745 rad/m, E = 0.6 m
DRIFT = {"odometry": {"right_radius_error": 0.03 + 0.00524, "left_radius_error": 0.03 - 0.00524}}


def end_error(result: HarnessResult) -> tuple[float, float]:
    end = result.end_pose  # ground truth
    return (math.hypot(end.x - NOMINAL_END[0], end.y - NOMINAL_END[1]),
            abs(math.remainder(end.theta - NOMINAL_END[2], 2.0 * math.pi)))


@pytest.fixture(scope="module")
def lms(disc: RobotProfile) -> HarnessResult:
    return run_plan(ROOM, disc, RETURN, START, HarnessConfig(timeout=200.0))


def test_lms_every_action_replies_ok_without_collision(lms: HarnessResult) -> None:
    assert lms.statuses == ["DONE"] * 5
    assert not lms.collided


def test_lms_contact_and_vertex_within_the_plan_tolerances(lms: HarnessResult) -> None:
    contact = lms.reports[1]
    assert contact.info["travelled"] <= 0.7
    assert abs(contact.info["distance"] - 0.15) <= 0.17
    window = lms.reports[3].info["vertex1_abscissa"]
    assert 2.86 <= window <= 2.86 + 0.67
    assert lms.reports[2].end_pose.theta == pytest.approx(0.0, abs=0.03)  # W1 on the right


def test_lms_ends_at_init(lms: HarnessResult) -> None:
    distance, heading = end_error(lms)
    assert distance <= 0.15
    assert heading <= 0.1


def test_lms_sensor_based_steps_absorb_odometric_drift() -> None:
    drifting = circular_profile(overrides=DRIFT)
    sensed = run_plan(ROOM, drifting, RETURN, START, HarnessConfig(timeout=200.0))
    blind = run_plan(ROOM, drifting, FREE, START, HarnessConfig(timeout=200.0))
    assert [r.status for r in sensed.reports] == [ActionStatus.DONE] * 5
    assert not sensed.collided
    assert end_error(sensed)[0] <= 0.15
    assert end_error(sensed)[0] < 0.5 * end_error(blind)[0]  # below the free-space baseline

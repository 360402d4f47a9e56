"""Missions LMS (fig. 4.7, table 4.1) and HVL (fig. 4.8, tables 4.2-4.3) in the harness, on the
digest §5.3-5.4 synthetic worlds."""

import math

import pytest
from sbc_hvl import HVL, HVL_GO, HVL_RETURN, A, B

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.body import RobotModel
from hilare_sbc.contact import MoveToContact
from hilare_sbc.free_space import Move, Turn
from hilare_sbc.harness import HarnessConfig, HarnessResult, circular_profile, run_plan, world_of
from hilare_sbc.parallelize import Parallelize
from hilare_sbc.plan import Plan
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


# -- HVL (fig. 4.8, tables 4.2-4.3) on the digest §5.4 synthetic world (sbc_hvl.py) ---------


@pytest.fixture(scope="module")
def hvl(disc: RobotProfile) -> HarnessResult:
    plan = Plan(RobotModel.from_profile(disc), requests=HVL_GO, task="go")
    plan.append(HVL_RETURN, task="return")  # C: the return plan, concatenated
    return run_plan(HVL, disc, plan, A, HarnessConfig(timeout=600.0))


def test_hvl_all_actions_reply_ok_without_collision(hvl: HarnessResult) -> None:
    assert hvl.statuses == ["DONE"] * (len(HVL_GO) + len(HVL_RETURN))
    assert [r.task for r in hvl.reports] == ["go"] * len(HVL_GO) + ["return"] * len(HVL_RETURN)
    assert not hvl.collided
    assert hvl.min_clearance > 0.0  # also past the unmodelled Note2 box


def test_hvl_vertex_events_fall_in_their_windows_and_switches_do_not_stop(
        hvl: HarnessResult) -> None:
    go_walls, go_corridor = hvl.reports[5].info, hvl.reports[11].info
    back = hvl.reports[len(HVL_GO) + 4].info
    assert 2.6 <= go_walls["vertex1_abscissa"] <= 2.6 + 0.87
    assert 5.22 <= go_walls["vertex2_abscissa"] <= 5.22 + 0.38
    assert 14.11 <= go_corridor["vertex1_abscissa"] <= 14.11 + 2.70
    assert 16.62 <= back["vertex1_abscissa"] <= 16.62 + 1.57
    assert 4.83 <= back["vertex2_abscissa"] <= 4.83 + 0.77
    assert go_walls["min_switch_speed"] > 0.05
    assert back["min_switch_speed"] > 0.05


def test_hvl_reaches_b_and_comes_back_near_a(hvl: HarnessResult) -> None:
    go_end = hvl.reports[len(HVL_GO) - 1].end_pose  # odometry = truth here (ideal odometry)
    assert math.hypot(go_end.x - B[0], go_end.y - B[1]) <= 0.2
    back = hvl.end_pose
    assert math.hypot(back.x - A.x, back.y - A.y) <= 0.5

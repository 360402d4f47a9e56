"""SBC_MAINTAIN_POSITION and SBC_LOSE_OBSTACLES (thesis §3.4, digest §3.5 proposals) in the
closed-loop harness: potentials, replies, no collision, clearances, bad input."""

import math

import numpy as np
import pytest
from sbc_scenarios import run, segment

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.body import RobotModel
from hilare_sbc.harness import Harness, HarnessConfig, world_of
from hilare_sbc.lose_obstacles import LoseObstacles
from hilare_sbc.maintain import MaintainPosition, attraction_force, attraction_potential
from hilare_sbc.plan import Plan, PlanOutput, PlanStatus
from hilare_sbc.status import ActionStatus
from hilare_sbc.tunables import MaintainGains

# -- the attraction of eq. 1.21 ------------------------------------------------------------


def test_attraction_is_the_gradient_of_the_hyperboloid_and_reaches_j_at_the_limit() -> None:
    g = MaintainGains()
    k, r = g.gain, g.softening
    e = np.array([0.2, -0.1])  # goal − q
    h = 1e-6
    d = float(np.hypot(*e))
    grad = (attraction_potential(d + h, k, r) - attraction_potential(d - h, k, r)) / (2 * h)
    np.testing.assert_allclose(attraction_force(e, k, r), grad * e / d, rtol=1e-6)
    at_limit = attraction_force(np.array([g.limit_distance, 0.0]), k, r)
    assert float(np.hypot(*at_limit)) == pytest.approx(g.limit_fraction * k)
    far = attraction_force(np.array([100.0, 0.0]), k, r)
    assert float(np.hypot(*far)) == pytest.approx(k, rel=1e-4)  # nearly constant far away


# -- maintain position -----------------------------------------------------------------------


def test_mp1_nothing_near_holds_still_for_the_duration(disc: RobotProfile) -> None:
    result = run(disc, [segment(3, -2, 3, 2)], [MaintainPosition(duration=5.0)],
                 Pose2D(0.0, 0.0, 0.0))
    assert result.statuses == ["DONE"]
    assert result.duration == pytest.approx(5.05, abs=0.1)
    assert math.hypot(result.end_pose.x, result.end_pose.y) < 0.005


def test_mp2_a_box_crossing_in_front_is_dodged_and_the_robot_comes_back(
        disc: RobotProfile) -> None:
    # a 0.3 m box moving at 0.1 m/s across the robot's front, 0.1 m into its disc
    crossing = {"type": "box", "center": [0.5, -2.5], "size": [0.3, 0.3],
                "velocity": [0.0, 0.1], "known": False}
    result = run(disc, [crossing], [MaintainPosition(duration=50.0)], Pose2D(0.0, 0.0, 0.0),
                 timeout=60.0)
    assert result.statuses == ["DONE"]
    assert not result.collided and result.min_clearance > 0.1
    info = result.reports[0].info
    assert info["max_error"] > 0.1  # it had to give way
    assert info["error"] <= 0.05  # and is back on the held point
    assert float(np.max(np.hypot(result.trace.x, result.trace.y))) < 0.3


def test_mp3_pushed_beyond_the_maximum_displacement_replies_position_lost(
        disc: RobotProfile) -> None:
    pushing = {"type": "segment", "points": [[1.0, -2.0], [1.0, 2.0]],
               "velocity": [-0.05, 0.0], "known": False}
    result = run(disc, [pushing], [MaintainPosition(max_displacement=0.3)],
                 Pose2D(0.0, 0.0, 0.0), timeout=60.0)
    assert result.statuses == ["POSITION_LOST"]
    assert "pushed 0.30 m" in str(result.reports[0].info["reason"])
    assert not result.collided and result.min_clearance > 0.1
    assert result.end_pose.x < -0.25  # it retreated in front of the wall
    assert abs(result.trace.v[-1]) < 0.02  # at rest before replying


def test_mp4_an_offset_point_is_reached_and_held(disc: RobotProfile) -> None:
    result = run(disc, [], [MaintainPosition(duration=15.0, dx=0.5, dy=0.2)],
                 Pose2D(1.0, 1.0, math.pi / 2))
    assert result.statuses == ["DONE"]
    end = result.end_pose
    pc = (end.x + 0.3 * math.cos(end.theta), end.y + 0.3 * math.sin(end.theta))
    # the start frame's (0.3 + 0.5, 0.2) with the robot facing +y is (1.0 − 0.2, 1.0 + 0.8)
    assert math.dist(pc, (0.8, 1.8)) <= 0.05


def test_mp5_without_a_duration_it_holds_until_abandoned(disc: RobotProfile) -> None:
    plan = Plan(RobotModel.from_profile(disc), requests=[MaintainPosition()])
    harness = Harness(world_of([segment(3, -2, 3, 2)]), disc, plan, Pose2D(),
                      HarnessConfig(timeout=20.0))

    def executive(h: Harness, out: PlanOutput) -> None:
        if h.time >= 8.0:
            h.plan.abandon()

    result = harness.run(executive)
    assert result.status is PlanStatus.ABANDONED
    assert result.reports[0].status is ActionStatus.ABORTED
    assert result.duration == pytest.approx(8.05, abs=0.1)  # at rest: the stop is immediate


@pytest.mark.parametrize(("fields", "message"), [
    ({"tolerance": -0.1}, "tolerance must be > 0"),
    ({"max_displacement": 0.05, "tolerance": 0.05}, "must exceed the tolerance"),
    ({"duration": 0.0}, "duration must be > 0"),
    ({"dx": math.nan}, "dx must be finite"),
    ({"dx": 1.0, "max_displacement": 0.5}, "within max_displacement"),
])
def test_maintain_position_refuses_impossible_parameters(fields: dict[str, float],
                                                         message: str) -> None:
    with pytest.raises(ValueError, match=message):
        MaintainPosition(**fields)


# -- lose obstacles --------------------------------------------------------------------------


def test_lo1_backs_away_from_a_wall_in_front_to_the_clearance(disc: RobotProfile) -> None:
    result = run(disc, [segment(0.38, -2, 0.38, 2)], [LoseObstacles(0.3)], Pose2D())
    assert result.statuses == ["DONE"]
    assert not result.collided
    assert result.trace.clearance[-1] >= 0.3  # true clearance, not only the perceived one
    assert result.trace.clearance[-1] <= 0.3 + 0.08  # braking from the cruise speed
    assert abs(result.end_pose.y) < 0.01 and abs(result.end_pose.theta) < 0.01  # straight
    assert float(np.max(np.abs(result.trace.v))) <= 0.15 + 1e-9  # the cruise bound


def test_lo2_leaves_a_corner_without_touching_the_side_wall(disc: RobotProfile) -> None:
    # wall 0.08 m ahead and 0.08 m on the right: backing out with the front control point
    # swung the rear into the right wall; the rear point leads instead
    result = run(disc, [segment(0.38, -2, 0.38, 2), segment(-2, -0.38, 2, -0.38)],
                 [LoseObstacles(0.3)], Pose2D())
    assert result.statuses == ["DONE"]
    assert not result.collided and result.min_clearance >= 0.07
    assert result.trace.clearance[-1] >= 0.3
    assert result.reports[0].phase == "LEAVE_BACKWARD"


def test_lo3_a_passage_narrower_than_the_clearance_cannot_be_left(disc: RobotProfile) -> None:
    # walls 0.1 m on both sides: no place within reach is 0.3 m from both; the front laser
    # sees the walls only ahead, so their push has a backward part: MAX_DISTANCE
    result = run(disc, [segment(-3, 0.4, 3, 0.4), segment(-3, -0.4, 3, -0.4)],
                 [LoseObstacles(0.3, max_travel=1.0)], Pose2D())
    assert result.statuses == ["MAX_DISTANCE"]
    assert not result.collided
    assert result.reports[0].info["travelled"] == pytest.approx(1.0, abs=0.02)
    assert abs(result.trace.v[-1]) < 0.02


def test_lo4_already_clear_replies_at_once_without_moving(disc: RobotProfile) -> None:
    result = run(disc, [segment(2, -2, 2, 2)], [LoseObstacles(0.3)], Pose2D())
    assert result.statuses == ["DONE"]
    assert result.duration == pytest.approx(0.05)
    assert result.end_pose == Pose2D()


def test_lo5_the_travel_budget_ends_it_with_max_distance(disc: RobotProfile) -> None:
    result = run(disc, [segment(0.38, -2, 0.38, 2)], [LoseObstacles(0.3, max_travel=0.1)],
                 Pose2D())
    assert result.statuses == ["MAX_DISTANCE"]
    assert "nearest obstacle still at" in str(result.reports[0].info["reason"])
    assert not result.collided


@pytest.mark.parametrize(("fields", "message"), [
    ({"clearance": 0.0}, "clearance must be > 0"),
    ({"clearance": -0.2}, "clearance must be > 0"),
    ({"max_travel": math.inf}, "max_travel must be finite"),
])
def test_lose_obstacles_refuses_impossible_parameters(fields: dict[str, float],
                                                      message: str) -> None:
    with pytest.raises(ValueError, match=message):
        LoseObstacles(**fields)

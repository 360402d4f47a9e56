"""SBC_WALL_FOLLOW on one wall and SBC_FOLLOW_CORRIDOR: digest §5.1 WF-1 to WF-7 and CF-1."""

import numpy as np
import pytest
from sbc_scenarios import box, run, segment

from hilare.models.geometry import Pose2D
from hilare.models.robot import RobotProfile
from hilare_sbc.corridor import FollowCorridor
from hilare_sbc.harness import HarnessResult
from hilare_sbc.status import ActionStatus, Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

WALL = [segment(-1.0, 0.0, 12.0, 0.0)]
END = Vertex(VertexType.NONE, 0.0, VertexAction.END_FOLLOW)
Y_STAR = 0.5 + 0.3  # d_w is the body clearance: centre at d_w + radius (DERIVATIONS.md §2)


def follow(length: float = 10.0, **kwargs: object) -> WallFollow:
    """WALL_FOLLOW_ONE(Right, d_w = 0.5, x_p = length) as one None/End_Follow wall."""
    return WallFollow((OneWall(Side.RIGHT, 0.5, length, 0.0, END),), **kwargs)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def wf1(disc: RobotProfile) -> HarnessResult:
    return run(disc, WALL, [follow()], Pose2D(0.0, 1.3, -0.2))


@pytest.fixture(scope="module")
def wf2(disc: RobotProfile) -> HarnessResult:
    return run(disc, WALL, [follow()], Pose2D(0.0, 1.3, -0.6))


def settle_time(result: HarnessResult) -> float:
    return float(result.trace.t[int(np.argmax(np.abs(result.trace.y - Y_STAR) < 0.05))])


def test_wf1_converges_to_the_follow_distance_and_stops_at_the_end(wf1: HarnessResult) -> None:
    tr = wf1.trace
    assert wf1.statuses == ["DONE"]
    assert float(tr.y.min()) >= Y_STAR - 0.02  # no overshoot into the wall
    assert wf1.end_pose.y == pytest.approx(Y_STAR, abs=0.02)
    assert wf1.end_pose.theta == pytest.approx(0.0, abs=0.02)  # α → 0
    assert wf1.end_pose.x == pytest.approx(10.0, abs=0.05)
    assert 35.0 <= wf1.duration <= 45.0
    cruise = tr.v[(tr.x > 4.0) & (tr.x < 8.0)]
    assert cruise == pytest.approx(np.full(cruise.size, 0.3), abs=0.02)  # a plateau
    # the approach angle stays bounded (below α_m = 0.5: the wall stays visible, §3.3.3)
    approaching = tr.y > Y_STAR + 0.05
    assert float(np.max(np.abs(tr.theta[approaching]))) < 0.5


def test_wf2_steeper_start_corrects_faster(wf1: HarnessResult, wf2: HarnessResult) -> None:
    assert wf2.statuses == ["DONE"]
    assert settle_time(wf2) < settle_time(wf1)
    assert float(wf2.trace.y.min()) >= Y_STAR - 0.02
    # Γ_α gives a large angular acceleration near the follow distance (fig. 3.14)
    spike = lambda r: float(np.max(np.abs(np.diff(r.trace.w)))) / 0.05  # noqa: E731
    assert spike(wf2) > 3.0 * spike(wf1)


def test_wf3_box_stuck_to_the_wall_is_part_of_the_wall(disc: RobotProfile) -> None:
    result = run(disc, [*WALL, box(4.3, 0.05, 0.6, 0.1)], [follow()], Pose2D(0.0, Y_STAR, 0.0))
    assert result.statuses == ["DONE"]
    tr = result.trace
    near = (tr.x > 3.0) & (tr.x < 6.0)
    assert float(np.max(np.abs(tr.y[near] - Y_STAR))) <= 0.1  # at most a small bump
    assert not result.collided


def test_wf4_obstacle_opposite_the_wall_breaks_the_follow_distance(disc: RobotProfile) -> None:
    result = run(disc, [*WALL, box(6.15, 1.3, 0.3, 0.3)], [follow()], Pose2D(0.0, Y_STAR, 0.0))
    assert result.statuses == ["DONE"]
    assert not result.collided
    tr = result.trace
    passing = (tr.x > 5.5) & (tr.x < 6.6)
    assert float(tr.y[passing].min()) < Y_STAR - 0.05  # moved toward the wall to pass
    assert result.end_pose.y == pytest.approx(Y_STAR, abs=0.03)  # and came back


def test_wf5_unavoidable_obstacle_is_a_local_minimum(disc: RobotProfile) -> None:
    result = run(disc, [*WALL, box(5.15, 1.35, 0.3, 2.3)], [follow()], Pose2D(0.0, Y_STAR, 0.0))
    report = result.reports[0]
    assert report.status is ActionStatus.LOCAL_MINIMUM
    assert not result.collided
    assert result.end_pose.x < 5.0 - 0.3
    moving = np.flatnonzero(np.abs(result.trace.v) > 0.02)
    stopped_for = report.end_time - float(result.trace.t[moving[-1]])
    assert stopped_for < 6.0  # reported within a few seconds of stopping


def test_wf6_steep_approach_is_refused_with_alpha_m(disc: RobotProfile) -> None:
    smooth = [segment(-1.0, 0.0, 12.0, 0.0, smooth=True)]
    refused = run(disc, smooth, [follow(max_approach_angle=0.5)], Pose2D(0.0, 2.0, -1.0))
    assert refused.reports[0].status is ActionStatus.BAD_APPROACH
    laser = run(disc, smooth, [follow(max_approach_angle=1.2)], Pose2D(0.0, 2.0, -1.0),
                use_sonar=False)
    assert laser.statuses == ["DONE"]
    assert laser.end_pose.y == pytest.approx(Y_STAR, abs=0.03)


def test_wf7_an_opening_is_crossed_only_if_not_wider_than_max_opening(disc: RobotProfile) -> None:
    gap = [segment(-1.0, 0.0, 5.0, 0.0), segment(5.8, 0.0, 12.0, 0.0)]
    crossed = run(disc, gap, [follow(max_opening=1.0)], Pose2D(0.0, Y_STAR, 0.0))
    stopped = run(disc, gap, [follow(max_opening=0.3)], Pose2D(0.0, Y_STAR, 0.0))
    assert crossed.statuses == ["DONE"]
    assert crossed.end_pose.x == pytest.approx(10.0, abs=0.05)
    assert stopped.reports[0].status is ActionStatus.WALL_LOST
    assert stopped.end_pose.x == pytest.approx(5.0, abs=0.1)  # at the gap's edge


def test_cf1_corridor_valley(disc: RobotProfile) -> None:
    corridor = [segment(0.0, 0.0, 15.0, 0.0), segment(0.0, 2.0, 15.0, 2.0)]
    result = run(disc, corridor, [FollowCorridor(12.5)], Pose2D(0.5, 0.5, 0.2))
    assert result.statuses == ["DONE"]
    assert result.end_pose.y == pytest.approx(1.0, abs=0.02)
    assert result.end_pose.theta == pytest.approx(0.0, abs=0.02)
    assert result.end_pose.x == pytest.approx(13.0, abs=0.05)
    assert not result.collided


def test_corridor_with_one_wall_is_not_a_corridor(disc: RobotProfile) -> None:
    result = run(disc, WALL, [FollowCorridor(5.0)], Pose2D(0.0, Y_STAR, 0.0))
    assert result.reports[0].status is ActionStatus.NOT_A_CORRIDOR


def test_wall_follow_with_no_wall_on_the_side(disc: RobotProfile) -> None:
    result = run(disc, WALL, [WallFollow((OneWall(Side.LEFT, 0.5, 3.0, 0.0, END),))],
                 Pose2D(0.0, Y_STAR, 0.0))
    assert result.reports[0].status is ActionStatus.NO_WALL
    assert result.end_pose.x == pytest.approx(0.0, abs=0.01)

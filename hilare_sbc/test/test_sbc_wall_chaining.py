"""SBC_WALL_FOLLOW chaining walls at vertices (thesis §3.6, Ch. 4): digest §5.2 WC-1 to WC-4."""

import math

import numpy as np
import pytest
from sbc_scenarios import run, segment

from hilare.models.geometry import Pose2D, wrap_angle
from hilare.models.robot import RobotProfile
from hilare_sbc.harness import HarnessResult
from hilare_sbc.status import ActionStatus, Side, VertexAction, VertexType
from hilare_sbc.wall_follow import OneWall, Vertex, WallFollow

D_W = 0.34
R = D_W + 0.3  # centre-to-vertex radius, d_w + E/2
CONVEX_SWITCH = Vertex(VertexType.CONVEX, math.pi / 2, VertexAction.SWITCH_WALL)
CONVEX_END = Vertex(VertexType.CONVEX, math.pi / 2, VertexAction.END_FOLLOW)
NONE_END = Vertex(VertexType.NONE, 0.0, VertexAction.END_FOLLOW)


def block(x_max: float) -> list[dict[str, object]]:
    return [{"type": "polygon", "points": [[-2, -3.2], [x_max, -3.2], [x_max, 0], [-2, 0]]}]


WC1 = WallFollow((OneWall(Side.RIGHT, D_W, 3.0, 1.0, CONVEX_SWITCH),
                  OneWall(Side.RIGHT, D_W, 2.8, 0.8, CONVEX_END)))
START = Pose2D(0.5, R, 0.0)


@pytest.fixture(scope="module")
def wc1(disc: RobotProfile) -> HarnessResult:
    return run(disc, block(4.0), [WC1], START)


def test_wc1_vertex_events_fall_in_their_windows(wc1: HarnessResult) -> None:
    assert wc1.statuses == ["DONE"]
    info = wc1.reports[0].info
    assert 3.0 <= info["vertex1_abscissa"] <= 4.0
    assert info["vertex1_abscissa"] == pytest.approx(3.5, abs=0.1)
    assert 2.8 <= info["vertex2_abscissa"] <= 3.6
    assert (info["vertex1_x"], info["vertex1_y"]) == pytest.approx((4.0, 0.0), abs=0.05)
    assert info["vertex1_source"] == "laser"


def test_wc1_rounds_the_convex_corner_at_radius_r_without_stopping(wc1: HarnessResult) -> None:
    tr = wc1.trace
    corner = (tr.x > 4.0) & (tr.y > 0.0)  # the quarter round V1 = (4, 0)
    rho = np.hypot(tr.x[corner] - 4.0, tr.y[corner])
    assert corner.sum() > 10
    assert np.all(np.abs(rho - R) <= 0.1)
    switching = np.array([p == "SWITCH" for p in tr.phase])
    assert float(tr.v[switching].min()) > 0.05  # switched on the fly
    assert not wc1.collided
    assert wc1.min_clearance > D_W - 0.06


def test_wc1_stops_abeam_the_last_vertex(wc1: HarnessResult) -> None:
    end = wc1.end_pose
    assert (end.x, end.y) == pytest.approx((4.0 + R, -3.2), abs=0.05)
    assert wrap_angle(end.theta + math.pi / 2) == pytest.approx(0.0, abs=0.05)


def test_wc1_with_sonar_monitoring_of_the_intermediate_vertex(disc: RobotProfile) -> None:
    # [K] B.3: selective sonar monitoring serves intermediate vertices; no laser at all here
    walls = WallFollow((OneWall(Side.RIGHT, D_W, 3.0, 1.0, CONVEX_SWITCH),
                        OneWall(Side.RIGHT, D_W, 2.0, 0.0, NONE_END)))
    result = run(disc, block(4.0), [walls], START, use_laser=False)
    assert result.statuses == ["DONE"]
    info = result.reports[0].info
    assert info["vertex1_source"] == "sonar"
    assert 3.0 <= info["vertex1_abscissa"] <= 4.0
    assert info["vertex1_x"] == pytest.approx(4.0, abs=0.1)
    end = result.end_pose
    assert (end.x, end.y) == pytest.approx((4.0 + R, -2.0), abs=0.1)
    assert wrap_angle(end.theta + math.pi / 2) == pytest.approx(0.0, abs=0.1)
    assert not result.collided


def test_wc2_concave_corner(disc: RobotProfile) -> None:
    walls = WallFollow((OneWall(Side.RIGHT, D_W, 2.5, 1.5,
                                Vertex(VertexType.CONCAVE, math.pi / 2, VertexAction.SWITCH_WALL)),
                        OneWall(Side.RIGHT, D_W, 2.0, 0.0, NONE_END)))
    result = run(disc, [segment(-1.0, 0.0, 4.0, 0.0), segment(4.0, 0.0, 4.0, 4.0)], [walls],
                 START)
    assert result.statuses == ["DONE"]
    tr = result.trace
    assert float(np.min(4.0 - tr.x - 0.3)) >= D_W - 0.02  # never closer than d_w to C
    assert 2.5 <= result.reports[0].info["vertex1_abscissa"] <= 4.0
    end = result.end_pose
    assert (end.x, end.y) == pytest.approx((4.0 - R, R + 2.0), abs=0.1)
    assert wrap_angle(end.theta - math.pi / 2) == pytest.approx(0.0, abs=0.1)
    assert not result.collided


def test_wc3_vertex_outside_the_window_is_not_found(disc: RobotProfile) -> None:
    result = run(disc, block(5.5), [WC1], START)
    report = result.reports[0]
    assert report.status is ActionStatus.VERTEX_NOT_FOUND
    assert "vertex1_abscissa" not in report.info
    assert 4.0 < report.info["progress"] < 4.3  # replied once past L1 + L2
    assert not result.collided


def test_wc4_none_end_follow_stops_after_l1(disc: RobotProfile) -> None:
    result = run(disc, [segment(-1.0, 0.0, 12.0, 0.0)],
                 [WallFollow((OneWall(Side.RIGHT, D_W, 2.0, 0.0, NONE_END),))],
                 Pose2D(0.0, R, 0.0))
    assert result.statuses == ["DONE"]
    assert result.end_pose.x == pytest.approx(2.0, abs=0.05)


def test_switch_side_moves_over_to_the_other_wall(disc: RobotProfile) -> None:
    # a corridor whose right wall ends: Switch_Side past L1, then follow the left wall
    world = [segment(-1.0, 0.0, 4.0, 0.0), segment(-1.0, 1.8, 12.0, 1.8)]
    walls = WallFollow((
        OneWall(Side.RIGHT, D_W, 2.0, 2.0, Vertex(VertexType.NONE, 0.0,
                                                  VertexAction.SWITCH_SIDE)),
        OneWall(Side.LEFT, D_W, 6.0, 0.0, NONE_END),
    ))
    result = run(disc, world, [walls], Pose2D(0.0, R, 0.0))
    assert result.statuses == ["DONE"]
    info = result.reports[0].info
    assert 2.0 <= info["vertex1_abscissa"] <= 2.2  # switched as soon as the window opened
    assert result.end_pose.y == pytest.approx(1.8 - R, abs=0.05)
    assert abs(result.end_pose.theta) < 0.05
    assert not result.collided

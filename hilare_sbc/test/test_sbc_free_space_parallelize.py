"""Free-space moves (fig. 4.3) and SBC_PARALLELIZE (§3.3.2; digest PA-1 to PA-3) in closed loop."""

import math

import numpy as np
import pytest
from sbc_scenarios import run, segment

from hilare.models.geometry import Pose2D, wrap_angle
from hilare.models.robot import RobotProfile
from hilare_sbc.free_space import Arc, Move, Turn
from hilare_sbc.parallelize import Parallelize
from hilare_sbc.status import ActionStatus, Direction, Side
from hilare_sbc.tunables import ParallelizeGains, Tunables

FAR = [segment(-9.0, -9.0, -9.0, -8.8)]  # something in the world, out of the way


def test_turn_move_and_arc_reach_their_odometric_goals(disc: RobotProfile) -> None:
    requests = [
        Turn(2.6),  # more than a half turn would be ambiguous if wrapped: it is not
        Move.of((0.5, 1.0), (-0.5, -0.5)),
        Arc(0.8, 1.0, Direction.FORWARD),
        Arc(-0.5, 0.8, Direction.BACKWARD),
    ]
    result = run(disc, FAR, requests, Pose2D(0.0, 0.0, 0.0))
    assert result.statuses == ["DONE"] * 4
    r = result.reports
    assert r[0].end_pose.theta == pytest.approx(2.6, abs=0.01)
    assert r[0].end_pose.x == 0.0 and r[0].end_pose.y == 0.0
    # Move: rotate first, then the signed length along the new heading
    h1 = 2.6 + 0.5
    x1, y1 = math.cos(h1), math.sin(h1)
    h2 = h1 - 0.5
    x2, y2 = x1 - 0.5 * math.cos(h2), y1 - 0.5 * math.sin(h2)
    assert (r[1].end_pose.x, r[1].end_pose.y) == pytest.approx((x2, y2), abs=0.01)
    assert wrap_angle(r[1].end_pose.theta - h2) == pytest.approx(0.0, abs=0.01)
    # Arc: radius r, heading change Δθ: chord 2 r sin(Δθ/2) along the mid heading
    start, end = r[2].start_pose, r[2].end_pose
    chord = math.hypot(end.x - start.x, end.y - start.y)
    assert chord == pytest.approx(2.0 * 1.0 * math.sin(0.4), abs=0.01)
    assert wrap_angle(end.theta - start.theta) == pytest.approx(0.8, abs=0.01)
    start, end = r[3].start_pose, r[3].end_pose
    heading = math.atan2(end.y - start.y, end.x - start.x)
    mid = start.theta - 0.25
    assert wrap_angle(heading - (mid + math.pi)) == pytest.approx(0.0, abs=0.02)  # backward
    assert math.hypot(end.x - start.x, end.y - start.y) == pytest.approx(
        2.0 * 0.8 * math.sin(0.25), abs=0.01)
    speeds = result.trace
    assert float(np.max(np.abs(speeds.v))) <= disc.v_max + 1e-9
    assert float(np.max(np.abs(speeds.w))) <= disc.w_max + 1e-9


WALL = [segment(-3.0, 0.0, 3.0, 0.0)]
START = Pose2D(0.0, 0.45, -math.pi / 2)  # facing the wall y = 0


def test_pa1_forced_rotation_then_alignment(disc: RobotProfile) -> None:
    result = run(disc, WALL, [Parallelize(0.6, Side.RIGHT)], START)
    assert result.statuses == ["DONE"]
    tr = result.trace
    assert float(np.max(np.abs(tr.x - START.x))) < 0.01  # j4: pure rotation
    assert float(np.max(np.abs(tr.y - START.y))) < 0.01
    assert result.end_pose.theta == pytest.approx(0.0, abs=math.radians(1.0))  # wall on the right
    assert result.reports[0].info["rotation"] >= 0.6
    assert result.duration < 10.0
    # fig. 3.9: the forced-rotation torque dominates first, then the alignment torque
    phases = np.array(tr.phase)
    forced = np.flatnonzero(phases == "FORCED_ROTATION")
    align = np.flatnonzero(phases == "ALIGN")
    assert forced.size and align.size and forced.max() < align.min()
    torque_theta = [tr.info[k]["torque_theta"] for k in forced]
    torque_alpha = [tr.info[k]["torque_alpha"] for k in align[:10]]
    assert torque_theta[0] > 0.0 and abs(torque_theta[-1]) < torque_theta[0]
    assert all(t > 0.0 for t in torque_alpha)  # Γ_α has the sign of Γ_θ at the switch


def test_pa2_minimum_rotation_removes_the_ambiguity(disc: RobotProfile) -> None:
    world = [*WALL, segment(-0.9, 0.1, -0.9, 1.5)]  # O2 on the robot's right at the start
    wrong = run(disc, world, [Parallelize(0.0, Side.RIGHT)], START)
    right = run(disc, world, [Parallelize(0.6, Side.RIGHT)], START)
    # θ_min = 0: parallel to O2 already, the robot keeps heading at the wall (fig. 3.7)
    assert wrong.statuses == ["DONE"]
    assert wrong.end_pose.theta == pytest.approx(-math.pi / 2, abs=0.02)
    assert right.statuses == ["DONE"]
    assert right.end_pose.theta == pytest.approx(0.0, abs=math.radians(1.0))


def test_pa3_too_small_a_minimum_rotation_leaves_no_wall_on_the_side(disc: RobotProfile) -> None:
    # the thesis warns of oscillation; with the side rule of DERIVATIONS.md §4 the wall in
    # front never counts as a side wall, so the action replies instead of oscillating
    tunables = Tunables(parallelize=ParallelizeGains(switch_slope=20.0))
    result = run(disc, WALL, [Parallelize(0.1, Side.RIGHT)], START, tunables)
    assert result.reports[0].status is ActionStatus.NO_WALL
    assert abs(result.end_pose.theta - START.theta) < 0.2


def test_parallelize_with_the_wall_on_the_left(disc: RobotProfile) -> None:
    result = run(disc, WALL, [Parallelize(-0.6, Side.LEFT)], START)
    assert result.statuses == ["DONE"]
    assert abs(wrap_angle(result.end_pose.theta - math.pi)) < math.radians(1.5)
